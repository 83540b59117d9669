"""/hand/joint_states delivered to another process at rate_hz 100 and 1000.

cable_node (colcon-built, its own process) plays a sine profile at ``rate_hz``; this
process subscribes (reliable, depth 100) from before it starts and counts what arrives.
The node reports at SIGINT how many it published and the stamps of the first and last;
the figure is received / published over the interval from the first message received
(sent in that interval = published x its share of the node's stamp span, timer-paced).

Run: ``PYTHONPATH=. .venv/bin/python -m bench.bench_cable_rate``
"""

from __future__ import annotations

import re
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.integration.ros_harness import Listener, NodeProcess, colcon_build, install_env  # noqa: E402


def measure(install: Path, env: dict, listener: Listener, rate_hz: float, seconds: float = 3.0) -> dict:
    from sensor_msgs.msg import JointState

    topic = "/hand/joint_states"
    listener.unsubscribe(topic)
    listener.subscribe(topic, JointState, depth=1000)
    node = NodeProcess.start(install, "cable_node", env, [f"rate_hz:={rate_hz}", "profile:=sine", "profile_period:=1.0"])
    try:
        listener.wait_for(topic, lambda m: len(m) > 0, timeout=20, procs=[node])
        time.sleep(seconds)
    finally:
        node.stop()
    time.sleep(0.3)
    msgs = listener.get(topic)
    m = re.search(r"published (\d+) joint states, stamps (\d+) to (\d+) ns", node.log())
    if not m:
        raise RuntimeError(f"cable_node did not report its count:\n{node.log()[-2000:]}")
    published, first, last = int(m.group(1)), int(m.group(2)), int(m.group(3))
    stamps = [x.header.stamp.sec * 10**9 + x.header.stamp.nanosec for x in msgs]
    t_recv0 = stamps[0]
    sent_in_window = published * (last - t_recv0) / (last - first) + 1
    received = sum(1 for s in stamps if s >= t_recv0)
    span = (stamps[-1] - stamps[0]) * 1e-9
    return {
        "rate_hz": rate_hz,
        "published": published,
        "received": received,
        "sent_in_window": round(sent_in_window),
        "received_over_sent": received / sent_in_window,
        "delivered_hz": (len(stamps) - 1) / span if span > 0 else 0.0,
        "published_hz": (published - 1) / ((last - first) * 1e-9),
    }


def run(quick: bool = False, install: Path | None = None) -> dict:
    """``quick``: 1.5 s per rate instead of 3; ``install``: reuse a colcon install (else build one)."""
    with tempfile.TemporaryDirectory() as tmp:
        install = install or colcon_build(REPO, Path(tmp))
        env = install_env(install)
        listener = Listener()
        try:
            rows = [measure(install, env, listener, r, seconds=1.5 if quick else 3.0) for r in (100.0, 1000.0)]
        finally:
            listener.close()
    return {"joint_states_rate": rows}


def main() -> None:
    res = run()
    print(f"{'rate_hz':>8} {'published':>10} {'received':>9} {'recv/sent':>10} {'delivered Hz':>13} {'published Hz':>13}")
    for r in res["joint_states_rate"]:
        print(f"{r['rate_hz']:8.0f} {r['published']:10d} {r['received']:9d} {r['received_over_sent']:10.4f} "
              f"{r['delivered_hz']:13.1f} {r['published_hz']:13.1f}")


if __name__ == "__main__":
    main()
