"""Replay msg_examples/bags/wrist_ramp through the node suite at increasing rate factors.

``run() -> dict``: starts the suite once from the source tree (cable_node with rate_hz 0.01,
kinematics_node, contact_node and grasp_node with config/handgrasp.yaml; ``python -m
handgrasp_ros.nodes.<node>`` processes), then for each rate factor in RATES plays the input bag
with bag_player, records the outputs with bag_recorder and counts them against the expected bag
(201 inputs: one message per input on every output topic, two on /hand/fingertips). ``complete``
= nothing dropped; ``equal`` = handgrasp_ros.bags.compare finds no mismatch. The result names
the highest rate factor with complete outputs. ``python bench/bench_replay.py`` prints a table.
Uses ROS_DOMAIN_ID of the environment.
"""

from __future__ import annotations

import re
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from handgrasp_ros import topics  # noqa: E402
from handgrasp_ros.bags import BagReader  # noqa: E402
from handgrasp_ros.bags.compare import compare_bags  # noqa: E402
from handgrasp_ros.tools.make_examples import (  # noqa: E402
    EXPECTED_TOPICS,
    params_file,
    source_command,
    source_env,
    start_recorder,
    start_suite,
    wait_ready,
)
from handgrasp_ros.tools.process import NodeProcess  # noqa: E402

RATES = (1, 2, 5, 10, 20, 50)
INPUT_BAG = REPO / "msg_examples" / "bags" / "wrist_ramp"
EXPECTED_BAG = REPO / "msg_examples" / "bags" / "wrist_ramp_expected"


def _counts(bag: Path) -> dict[str, int]:
    with BagReader(bag) as r:
        return {t: i.count for t, i in r.topics.items()}


def run(rates=RATES, work: Path | None = None) -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    work = work or Path(tempfile.mkdtemp(prefix="bench_replay_"))
    expected = _counts(EXPECTED_BAG)
    n_inputs = _counts(INPUT_BAG)[topics.WRIST_ANGLE]
    logs = work / "logs"
    procs = start_suite(logs)
    rclpy.init()
    node = rclpy.create_node("bench_replay")
    verdicts: list[int] = []
    node.create_subscription(DiagnosticArray, topics.VERDICT, lambda m: verdicts.append(1), 1000)
    rows = []
    try:
        for rate in rates:
            out = work / f"rate_{rate}"
            rec = start_recorder(out, EXPECTED_TOPICS, logs, name="bag_recorder")
            try:
                wait_ready(node, EXPECTED_TOPICS, {**procs, "bag_recorder": rec})
                verdicts.clear()
                player = NodeProcess("bag_player", source_command("bag_player") + ["--ros-args", "--params-file", str(
                    params_file(logs / f"player_{rate}.yaml", {"bag": str(INPUT_BAG), "rate": float(rate),
                                                                "wait_for_subscribers": 1}))],
                    source_env(), logs / f"bag_player_{rate}.log")
                t0 = time.monotonic()
                last, last_change = 0, time.monotonic()
                while time.monotonic() - t0 < 60:
                    rclpy.spin_once(node, timeout_sec=0.01)
                    if len(verdicts) != last:
                        last, last_change = len(verdicts), time.monotonic()
                    if len(verdicts) >= n_inputs or (not player.alive() and time.monotonic() - last_change > 3.0):
                        break
                player.stop(timeout=30)
                m = re.search(r"published (\d+) messages in ([\d.]+) s wall time, achieved rate factor ([\d.e+]+)",
                              player.log())
                time.sleep(0.3)
            finally:
                rec.stop(timeout=30)
            got = _counts(out)
            missing = sum(max(expected[t] - got.get(t, 0), 0) for t in expected)  # (+1 latched force_closure is no loss)
            report = compare_bags(out, EXPECTED_BAG, since_first=topics.JOINT_STATES)
            rows.append({"rate": rate, "achieved_rate": float(m.group(3)) if m else float("nan"),
                         "play_wall_s": float(m.group(2)) if m else float("nan"),
                         "outputs": sum(got.values()), "expected_outputs": sum(expected.values()),
                         "dropped": missing, "complete": missing == 0, "equal": report.equal,
                         "mismatches": len(report.mismatches),
                         "verdicts": got.get(topics.VERDICT, 0), "inputs": n_inputs})
    finally:
        for p in procs.values():
            p.stop()
        node.destroy_node()
        rclpy.try_shutdown()
    complete = [r["rate"] for r in rows if r["complete"]]
    return {"rows": rows, "max_complete_rate": max(complete) if complete else None, "work": str(work)}


def main() -> int:
    res = run()
    print(f"replay of {INPUT_BAG.relative_to(REPO)} ({res['rows'][0]['inputs']} wrist angles, ~2 s at 100 Hz) "
          "through cable/kinematics/contact/grasp nodes")
    print(f"{'rate':>5} {'achieved':>9} {'play s':>7} {'outputs':>13} {'dropped':>8} {'verdicts':>9} {'equal':>6}")
    for r in res["rows"]:
        print(f"{r['rate']:>5} {r['achieved_rate']:>9.3g} {r['play_wall_s']:>7.3f} "
              f"{r['outputs']:>6}/{r['expected_outputs']:<6} {r['dropped']:>8} {r['verdicts']:>5}/{r['inputs']:<3} "
              f"{'yes' if r['equal'] else 'no':>6}")
    print(f"highest rate factor with complete outputs: {res['max_complete_rate']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
