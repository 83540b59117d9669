"""Service time of each node's callback, in one process (no transport): where the pipeline spends CPU.

The nodes are built as in their processes (package config files: the cup-sized cylinder,
gravity [0, -1, 0]) and their callbacks are called directly with the messages the previous
stage publishes, over the same triangle sweep as :mod:`bench.pipeline_common` (200 inputs per
sweep). Publishers are kept (they serialise for no subscriber). Reports per node the median and
p99 callback time and the rate it could sustain on one core (1 / mean). ``--profile NODE``
prints a cProfile of that node's callback.

``python -m bench.profile_nodes [--n 600] [--profile grasp_node]``; :func:`run` returns a dict.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def _load_params(node_name: str) -> list[str]:
    return ["--ros-args", "--params-file", str(REPO / "config" / "handgrasp.yaml")]


def _grasp_step(grasp, gj, cloud) -> None:
    grasp.on_joint_state(gj)
    grasp.on_contacts(cloud)


def _kin_step(kin, hj, gj) -> None:
    kin.on_joint_state("/hand/joint_states", hj)
    kin.on_joint_state("/grasp/joint_states", gj)


def run(n: int = 600, profile: str | None = None) -> dict:
    import rclpy
    from std_msgs.msg import Float64

    from bench.pipeline_common import Pipeline

    if rclpy.ok():  # a context left by an earlier benchmark of the runner: start afresh with the params files
        rclpy.try_shutdown()
    rclpy.init(args=_load_params("cable_node"))
    from handgrasp_ros.nodes.cable_node import CableNode
    from handgrasp_ros.nodes.contact_node import ContactNode
    from handgrasp_ros.nodes.grasp_node import GraspNode
    from handgrasp_ros.nodes.kinematics_node import KinematicsNode

    nodes = {"cable_node": CableNode(), "contact_node": ContactNode(), "grasp_node": GraspNode(),
             "kinematics_node": KinematicsNode()}
    cable, contact, grasp, kin = (nodes[k] for k in ("cable_node", "contact_node", "grasp_node", "kinematics_node"))
    # The two stages work off their inputs on a thread of their own (nodes/input_queue.py); here
    # each input is processed in the callback that took it, so its time is the stage's cost per input.
    contact.queue.put = contact._process_joint_state  # type: ignore[method-assign]
    grasp.queue.put = lambda item: grasp._analyse(*item)  # type: ignore[method-assign]
    captured: dict[str, list] = {}

    def tap(node, attr, key):
        pub = getattr(node, attr)
        orig = pub.publish

        def publish(msg, orig=orig):
            captured.setdefault(key, []).append(msg)
            orig(msg)
        pub.publish = publish  # type: ignore[method-assign]

    tap(cable, "pub_js", "hand_js")
    tap(contact, "pub_js", "grasp_js")
    tap(contact, "pub_contacts", "cloud")
    folds = Pipeline.folds(n, 100.0)
    msgs = [Float64(data=cable.cable.wrist_angle_for_fold(float(s))) for s in folds]
    times = {k: [] for k in nodes}
    prof = cProfile.Profile() if profile else None
    clock = time.perf_counter

    def timed(name, fn, *a):
        if prof is not None and name == profile:
            prof.enable()
        t = clock()
        fn(*a)
        times[name].append(clock() - t)
        if prof is not None and name == profile:
            prof.disable()

    # warm-up (first closure, first analysis)
    for m in msgs[:5]:
        cable.on_wrist_angle(m)
        contact.on_joint_state(captured["hand_js"][-1])
        grasp.on_joint_state(captured["grasp_js"][-1])
        grasp.on_contacts(captured["cloud"][-1])
    times = {k: [] for k in nodes}
    analysed0 = grasp.analysed
    for m in msgs:
        timed("cable_node", cable.on_wrist_angle, m)
        hj = captured["hand_js"][-1]
        timed("contact_node", contact.on_joint_state, hj)
        gj, cl = captured["grasp_js"][-1], captured["cloud"][-1]
        timed("grasp_node", _grasp_step, grasp, gj, cl)
        timed("kinematics_node", _kin_step, kin, hj, gj)
    out = {"inputs": n, "grasp_analyses": grasp.analysed - analysed0, "nodes": {}}
    for k, v in times.items():
        a = np.array(v) * 1e3
        out["nodes"][k] = {"median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)),
                           "mean_ms": float(a.mean()), "max_rate_hz": float(1e3 / a.mean())}
    if prof is not None and prof.getstats():
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("cumulative").print_stats(35)
        out["profile"] = s.getvalue()
    for node in nodes.values():
        node.destroy_node()
    rclpy.try_shutdown()
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=600)
    ap.add_argument("--profile", choices=("cable_node", "contact_node", "grasp_node", "kinematics_node"))
    a = ap.parse_args()
    r = run(a.n, a.profile)
    print(f"{r['inputs']} inputs, {r['grasp_analyses']} full grasp analyses (the rest cached)")
    for k, v in r["nodes"].items():
        print(f"{k:<16} median {v['median_ms']:7.3f} ms  p99 {v['p99_ms']:7.3f} ms  mean {v['mean_ms']:7.3f} ms  "
              f"-> {v['max_rate_hz']:7.0f} Hz on one core")
    if "profile" in r:
        print(r["profile"])
