"""kinematics_node throughput across processes: joint states in, fingertip poses out per second.

The node is built with colcon and started as its own process (as the integration tests do).
This process publishes 14-joint JointStates on ``/hand/joint_states`` (reliable, depth 1000)
at a paced rate and as fast as it can, and counts the PoseArrays that come back on
``/hand/fingertips`` (stamps identify each message): throughput is received messages per
second between the first send and the last receive; lost = sent - received.

Run: ``PYTHONPATH=. /path/to/venv/bin/python -m bench.bench_kinematics_node``
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.integration.ros_harness import Listener, NodeProcess, colcon_build, install_env  # noqa: E402


def measure(listener: Listener, rate_hz: float | None, n: int) -> dict:
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import JointState

    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics.model import HandKinematics

    config = load_hand_config()
    kin = HandKinematics(config)
    listener.clear("/hand/fingertips")
    pub = listener.publisher("/hand/joint_states", JointState)
    msgs = []
    for i in range(n):
        m = JointState()
        m.header.stamp = Time(sec=1000 + i // 1000, nanosec=i % 1000)
        m.name = list(config.joint_names)
        m.position = [float(x) for x in kin.angles_from_folds((i % 100) / 100.0)]
        msgs.append(m)
    period = 0.0 if rate_hz is None else 1.0 / rate_hz
    t0 = time.perf_counter()
    for i, m in enumerate(msgs):
        if period:
            while time.perf_counter() < t0 + i * period:
                pass
        pub.publish(m)
    t_sent = time.perf_counter()
    deadline = t_sent + 10.0
    last_count, last_change = -1, time.perf_counter()
    while time.perf_counter() < deadline:
        c = len(listener.get("/hand/fingertips"))
        if c >= n:
            break
        if c != last_count:
            last_count, last_change = c, time.perf_counter()
        elif time.perf_counter() - last_change > 1.5:
            break
        time.sleep(0.005)
    got = listener.get("/hand/fingertips")
    t_last = time.perf_counter() if not got else last_change if len(got) < n else time.perf_counter()
    received = len({(g.header.stamp.sec, g.header.stamp.nanosec) for g in got})
    return {"rate_hz": rate_hz, "sent": n, "received": received, "lost": n - received,
            "send_s": t_sent - t0, "throughput_hz": received / max(t_last - t0, 1e-9)}


def run(n: int = 3000, install: Path | None = None) -> dict:
    """``install``: reuse a colcon install (else build one)."""
    from geometry_msgs.msg import PoseArray
    from sensor_msgs.msg import JointState

    with tempfile.TemporaryDirectory() as d:
        install = install or colcon_build(REPO, Path(d))
        env = install_env(install)
        listener = Listener()
        listener.subscribe("/hand/fingertips", PoseArray, depth=10000)
        listener.publisher("/hand/joint_states", JointState)
        node = NodeProcess.start(install, "kinematics_node", env)
        try:
            listener.wait_for_subscribers("/hand/joint_states", timeout=20)
            time.sleep(0.5)
            results = [measure(listener, r, n) for r in (500.0, 1000.0, 2000.0, None)]
        finally:
            node.stop()
            listener.close()
    return {"runs": results}


def main() -> None:
    r = run()
    print("kinematics_node: /hand/joint_states (14 joints) in -> /hand/fingertips (PoseArray) out, across processes")
    print(f"{'send rate':>12}{'sent':>8}{'received':>10}{'lost':>7}{'out msgs/s':>12}")
    for x in r["runs"]:
        rate = "flood" if x["rate_hz"] is None else f"{x['rate_hz']:.0f} Hz"
        print(f"{rate:>12}{x['sent']:>8}{x['received']:>10}{x['lost']:>7}{x['throughput_hz']:>12.0f}")


if __name__ == "__main__":
    main()
