"""Bench the bag nodes: recorder throughput (nothing lost), the player's top rate factor, and the
recorder's loss inside a running pipeline against a subscriber of the same run.

``bench_recorder_pipeline(rate)``: the four pipeline nodes (colcon build, see
:mod:`bench.pipeline_common`) driven at ``rate`` Hz while ``bag_recorder`` records every suite
topic; the driver's own subscriptions (``/hand/joint_states``, ``/grasp/joint_states``,
``/grasp/verdict``, ``/hand/fingertips``, ``/grasp/fingertips``) are the reference: lost = stamps
the driver received that are not in the bag, per topic (and ``/grasp/wrench/<finger>`` against
the verdicts: one wrench per finger per verdict). Target 0.

``run() -> dict``; ``python bench/bench_bags.py`` prints a table. Nodes run from this source tree
(``python -m handgrasp_ros.nodes.<node>``) in their own processes, with ROS_DOMAIN_ID from the
environment (set one of your own).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

JOINTS = [f"j{i}" for i in range(14)]

PUBLISHER = textwrap.dedent("""
    import sys, time, rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    rate, seconds = float(sys.argv[1]), float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    pub = node.create_publisher(JointState, "/bench/js", QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
    while pub.get_subscription_count() == 0:
        time.sleep(0.01)
    time.sleep(0.5)
    msg = JointState(name=[f"j{i}" for i in range(14)], position=[0.0] * 14)
    n, t0 = 0, time.monotonic()
    while (now := time.monotonic()) - t0 < seconds:
        if rate > 0 and n >= (now - t0) * rate:
            time.sleep(0.0002)
            continue
        msg.position[0] = float(n)
        msg.header.stamp.sec = n
        pub.publish(msg)
        n += 1
    pub.wait_for_all_acked()
    print(n, time.monotonic() - t0, flush=True)
""")


def _env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(REPO), PYTHONUNBUFFERED="1")


def _node(name: str, *params: str, log: Path) -> subprocess.Popen:
    args = [sys.executable, "-m", f"handgrasp_ros.nodes.{name}", "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, env=_env(), stdout=open(log, "w"), stderr=subprocess.STDOUT, start_new_session=True)


def bench_recorder(tmp: Path, rate: float, seconds: float = 3.0) -> dict:
    """Record /bench/js published at ``rate`` Hz (0 = as fast as possible) for ``seconds``."""
    from handgrasp_ros.bags import BagReader

    bag = tmp / f"rec_{int(rate)}"
    rec = _node("bag_recorder", f"output:={bag}", "topics:=['/bench/js']", "types:=['sensor_msgs/msg/JointState']",
                log=tmp / f"rec_{int(rate)}.log")
    pub = subprocess.run([sys.executable, "-c", PUBLISHER, str(rate), str(seconds)], env=_env(),
                         capture_output=True, text=True, timeout=120)
    sent, wall = pub.stdout.split()
    os.killpg(rec.pid, signal.SIGINT)
    rec.wait(60)
    with BagReader(bag) as r:
        recorded = r.topics["/bench/js"].count if "/bench/js" in r.topics else 0
    return {"target_hz": rate or "max", "sent": int(sent), "recorded": recorded,
            "msgs_per_s": int(sent) / float(wall), "lost": int(sent) - recorded}


def bench_player(tmp: Path, rate: float, n: int = 1000) -> dict:
    """Play a 100 Hz joint-state bag of ``n`` messages at ``rate`` while a subscriber counts."""
    import numpy as np
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from handgrasp_ros.bags import BagWriter, default_qos
    from handgrasp_ros.bags.typedefs import typestore

    bag = tmp / "play_100hz"
    if not bag.exists():
        store = typestore()
        T = store.types
        with BagWriter(bag) as w:
            w.add_topic("/bench/js", "sensor_msgs/msg/JointState", [default_qos()])
            for i in range(n):
                hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=i, nanosec=0), frame_id="palm")
                msg = T["sensor_msgs/msg/JointState"](header=hdr, name=JOINTS, position=np.full(14, float(i)),
                                                     velocity=np.zeros(0), effort=np.zeros(0))
                w.write("/bench/js", 1_700_000_000 * 10**9 + i * 10_000_000, bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState")))
    if not rclpy.ok():
        rclpy.init()
    node = rclpy.create_node("bench_counter")
    got: list[float] = []
    node.create_subscription(JointState, "/bench/js", lambda m: got.append(m.position[0]),
                             QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [rclpy.spin_once(node, timeout_sec=0.05) for _ in iter(stop.is_set, True)])
    spinner.start()
    log = tmp / f"play_{rate:g}.log"
    player = _node("bag_player", f"bag:={bag}", f"rate:={float(rate)}", "wait_for_subscribers:=1", log=log)
    player.wait(300)
    time.sleep(0.5)
    stop.set()
    spinner.join()
    node.destroy_node()
    text = log.read_text()
    achieved = float(text.split("achieved rate factor ")[1].split()[0]) if "achieved rate factor" in text else float("nan")
    in_order = got == sorted(got)
    return {"rate": rate or "max", "received": len(got), "expected": n, "lost": n - len(got),
            "achieved_factor": achieved, "in_order": in_order}


def _wait_matched(rec, need, timeout: float = 60.0) -> None:
    """Until bag_recorder has logged a matched publisher on every topic of ``need`` (its reader
    matched the writer: nothing published from then on is lost at the start of the recording)."""
    deadline = time.monotonic() + timeout
    while True:
        log = rec.log()
        missing = [t for t in need if not re.search(rf"matched [1-9]\d* publisher\(s\) on {re.escape(t)}$", log, re.M)]
        if not missing:
            return
        if not rec.alive() or time.monotonic() > deadline:
            raise RuntimeError(f"bag_recorder matched no publisher on {missing}:\n{log[-2000:]}")
        time.sleep(0.05)


def bench_recorder_pipeline(tmp: Path, rates=(100.0, 300.0), seconds: float = 10.0,
                            install: Path | None = None) -> list[dict]:
    """The recorder inside the pipeline at each of ``rates``: messages missing from the bag that a
    subscriber of the same run received (see the module docstring)."""
    from bench.pipeline_common import Pipeline, build
    from handgrasp_ros import topics
    from handgrasp_ros.bags import BagReader
    from handgrasp_ros.bags.typedefs import typestore
    from tests.integration.ros_harness import NodeProcess, install_env

    install = install or build(tmp / "ws")
    rows = []
    pipe = Pipeline(install)
    try:
        pipe.wait_ready()
        for rate in rates:
            bag = tmp / f"pipeline_{int(rate)}"
            params = tmp / f"rec_{int(rate)}.yaml"
            params.write_text(f"/**:\n  ros__parameters:\n    output: '{bag}'\n")
            rec = NodeProcess.start(install, "bag_recorder", install_env(install), params_file=params).wait_started()
            t_match = time.monotonic()
            _wait_matched(rec, [*pipe.TOPICS, *(topics.finger_wrench(f) for f in topics.FINGERS)])
            matched_after = time.monotonic() - t_match
            time.sleep(0.5)  # the writers' side of each match (DDS discovers both directions apart)
            r = pipe.drive(rate, seconds)
            time.sleep(1.0)
            if rec.stop(60) != 0 or not (bag / "metadata.yaml").exists():
                raise RuntimeError(f"bag_recorder did not finalise {bag}:\n{rec.log()[-2000:]}")
            store = typestore()
            in_bag: dict[str, set] = {}
            with BagReader(bag) as rd:
                for m in rd.messages():
                    msg = store.deserialize_cdr(m.data, m.msgtype)
                    h = getattr(msg, "header", None)
                    if h is not None:
                        in_bag.setdefault(m.topic, set()).add((h.stamp.sec, h.stamp.nanosec))
            lost = {t: len(set(r.recv[t]) - in_bag.get(t, set())) for t in pipe.TOPICS}
            order = sorted(set().union(*(r.recv[t] for t in pipe.TOPICS)))
            rank = {k: i / max(len(order) - 1, 1) for i, k in enumerate(order)}
            where = sorted(rank[k] for t in pipe.TOPICS for k in set(r.recv[t]) - in_bag.get(t, set()))
            verdicts = set(r.recv[topics.VERDICT])
            for f in topics.FINGERS:
                t = topics.finger_wrench(f)
                lost[t] = len(verdicts - in_bag.get(t, set()))
            rows.append({"rate_hz": rate, "inputs": r.n, "seconds": seconds, "recorder_matched_after_s": matched_after,
                         "received_by_subscriber": sum(len(r.recv[t]) for t in pipe.TOPICS) + 5 * len(verdicts),
                         "lost": sum(lost.values()), "lost_per_topic": {t: n for t, n in lost.items() if n},
                         "lost_at_fraction_of_run": [round(x, 3) for x in where],
                         "recorder_exit": rec.proc.returncode})
    finally:
        pipe.close()
    return rows


def run(quick: bool = False, pipeline: bool = True, install: Path | None = None) -> dict:
    """``quick``: 1.5 s recordings and player rates 10, 200 and max only (pipeline runs of 4 s)."""
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        rec = [bench_recorder(tmp, r, seconds=1.5 if quick else 3.0) for r in (1000.0, 5000.0, 0.0)]
        play = [bench_player(tmp, r) for r in ((10.0, 200.0, 0.0) if quick else (1.0, 10.0, 50.0, 200.0, 500.0, 0.0))]
        in_pipe = bench_recorder_pipeline(tmp, seconds=4.0 if quick else 10.0, install=install) if pipeline else []
    lossless_rec = [r["msgs_per_s"] for r in rec if r["lost"] == 0]
    lossless_play = [p["achieved_factor"] for p in play if p["lost"] == 0]
    return {"recorder": rec, "player": play, "recorder_in_pipeline": in_pipe,
            "recorder_max_lossless_msgs_per_s": max(lossless_rec) if lossless_rec else 0.0,
            "player_max_lossless_rate_factor": max(lossless_play) if lossless_play else 0.0}


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--pipeline-only", action="store_true", help="only the recorder's loss in the pipeline")
    a = ap.parse_args()
    if a.pipeline_only:
        with tempfile.TemporaryDirectory() as d:
            rows = bench_recorder_pipeline(Path(d), seconds=4.0 if a.quick else 10.0)
        for x in rows:
            print(f"recorder in the pipeline at {x['rate_hz']:.0f} Hz: {x['lost']} of {x['received_by_subscriber']} "
                  f"messages a subscriber received are missing from the bag {x['lost_per_topic'] or ''}"
              + (f" at {x['lost_at_fraction_of_run'][:10]} of the run" if x['lost'] else ""))
        sys.exit(0)
    res = run(quick=a.quick)
    print(f"{'recorder target':>16} {'sent':>7} {'recorded':>9} {'lost':>5} {'msg/s':>9}")
    for r in res["recorder"]:
        print(f"{str(r['target_hz']):>16} {r['sent']:>7} {r['recorded']:>9} {r['lost']:>5} {r['msgs_per_s']:>9.0f}")
    print(f"{'player rate':>16} {'received':>9} {'lost':>5} {'achieved':>9} {'in order':>9}")
    for p in res["player"]:
        print(f"{str(p['rate']):>16} {p['received']:>9} {p['lost']:>5} {p['achieved_factor']:>9.3g} {str(p['in_order']):>9}")
    for x in res["recorder_in_pipeline"]:
        print(f"recorder in the pipeline at {x['rate_hz']:.0f} Hz: {x['lost']} of {x['received_by_subscriber']} "
              f"messages a subscriber received are missing from the bag {x['lost_per_topic'] or ''}"
              + (f" at {x['lost_at_fraction_of_run'][:10]} of the run" if x['lost'] else ""))
    print(f"recorder: {res['recorder_max_lossless_msgs_per_s']:.0f} msg/s lossless; "
          f"player: rate factor {res['player_max_lossless_rate_factor']:.3g} lossless on a 100 Hz joint-state bag")
