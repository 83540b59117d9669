"""Generate ``msg_examples/``: one YAML message per topic and two small replay bags, from a real run.

``python -m handgrasp_ros.tools.make_examples [--out msg_examples] [--logs DIR]``

Runs the node suite from the source tree (``python -m handgrasp_ros.nodes.<node>`` processes:
cable_node, kinematics_node, contact_node and grasp_node with ``config/handgrasp.yaml``), records every suite topic with the suite's own ``bag_recorder``,
publishes a wrist-flexion ramp on ``/hand/wrist_angle`` (0 to 1.05 rad, 201 messages at 100 Hz,
~2 s) and then one IK target, and writes

* ``<out>/<topic>.yaml``: one message per input and output topic in the field layout
  ``ros2 topic pub`` accepts (``message_to_dict`` of the last recorded message; the inputs the
  run does not publish, ``/hand/cable_excursion``, ``/grasp/object`` and ``/grasp/object_pose``,
  are made by hand), and ``<out>/index.yaml`` (file -> topic, type);
* ``<out>/bags/wrist_ramp/``: the input (``/hand/wrist_angle`` only), as recorded;
* ``<out>/bags/wrist_ramp_expected/``: the outputs of that input (:data:`EXPECTED_TOPICS`).

cable_node runs with ``rate_hz`` :data:`REPLAY_RATE_HZ` (a timer period of 100 s) so that every
joint state is the answer to one input: nothing is published by the timer during the run, and a
replay of the input bag must give exactly the outputs of the expected bag
(``python -m handgrasp_ros.bags.compare``). The run's DDS domain is ``ROS_DOMAIN_ID`` of the
environment. Running it again replaces the examples (the bags only with ``--force``).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
import yaml

from handgrasp_ros import topics
from handgrasp_ros.resources import node_parameters
from handgrasp_ros.spatial import quat_from_rpy, quat_to_xyzw
from handgrasp_ros.tools.process import NodeProcess

REPO = Path(__file__).resolve().parents[2]
SUITE = ("cable_node", "kinematics_node", "contact_node", "grasp_node")
#: cable_node's timer rate in replay runs: one tick per 100 s, so outputs follow the inputs only.
REPLAY_RATE_HZ = 0.01
INPUT_TOPICS = (topics.WRIST_ANGLE,)
#: The outputs stored in the expected bag (markers left out: large, and derived from these).
EXPECTED_TOPICS = (
    topics.FOLD, topics.JOINT_STATES, topics.FINGERTIPS, topics.GRASP_JOINT_STATES, topics.GRASP_FINGERTIPS,
    topics.CONTACTS,
    *(topics.finger_wrench(f) for f in topics.FINGERS + ("palm",)), topics.WRENCH_NET,
    topics.CABLE_TENSION, topics.FORCE_CLOSURE, topics.VERDICT,
)
RAMP_N, RAMP_STOP_RAD, RAMP_HZ = 201, 1.05, 100.0
IK_FINGER, IK_TARGET = "index", (0.10, 0.0285, -0.03)


def ramp(n: int = RAMP_N, stop: float = RAMP_STOP_RAD) -> list[float]:
    """The wrist-flexion ramp (rad): open to almost a full fold (1.0526 rad folds completely)."""
    return [float(x) for x in np.linspace(0.0, stop, n)]


def file_name(topic: str) -> str:
    return topic.strip("/").replace("/", "_") + ".yaml"


def node_ros_args(node: str, repo: Path = REPO, cable_rate_hz: float = REPLAY_RATE_HZ,
                  overrides: Mapping[str, Mapping[str, str]] | None = None) -> list[str]:
    """``--ros-args`` of a suite node for a replay run (config files of ``repo``, ``-p`` overrides)."""
    args = ["--ros-args"]
    args += ["--params-file", str(repo / "config" / "handgrasp.yaml")]
    params = {"rate_hz": repr(float(cable_rate_hz))} if node == "cable_node" else {}
    params.update((overrides or {}).get(node, {}))
    for k, v in params.items():  # node-qualified: wins over the node's own section of the file
        args += ["-p", f"{node}:{k}:={v}"]
    return args


def source_command(node: str) -> list[str]:
    return [sys.executable, "-m", f"handgrasp_ros.nodes.{node}"]


def source_env(repo: Path = REPO) -> dict[str, str]:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(repo), env.get("PYTHONPATH", "")]))
    return env


def params_file(path: Path, params: Mapping[str, object]) -> Path:
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": dict(params)}}))
    return path


def start_suite(logs: Path, command: Callable[[str], list[str]] = source_command, env: Mapping[str, str] | None = None,
                repo: Path = REPO, cable_rate_hz: float = REPLAY_RATE_HZ,
                overrides: Mapping[str, Mapping[str, str]] | None = None) -> dict[str, NodeProcess]:
    env = env if env is not None else source_env(repo)
    logs.mkdir(parents=True, exist_ok=True)
    return {n: NodeProcess(n, command(n) + node_ros_args(n, repo, cable_rate_hz, overrides), env, logs / f"{n}.log")
            for n in SUITE}


def start_recorder(output: Path, record: Sequence[str], logs: Path, name: str = "bag_recorder",
                   command: Callable[[str], list[str]] = source_command, env: Mapping[str, str] | None = None) -> NodeProcess:
    pf = params_file(logs / f"{name}.params.yaml", {"output": str(output), "topics": list(record),
                                                      "discovery_period": 0.2})
    argv = command("bag_recorder") + ["--ros-args", "-r", f"__node:={name}", "--params-file", str(pf)]
    return NodeProcess(name, argv, env if env is not None else source_env(), logs / f"{name}.log")


#: The suite nodes that must subscribe each topic before input flows (the recorder comes on top).
DOWNSTREAM = {
    topics.WRIST_ANGLE: {"cable_node"},
    topics.JOINT_STATES: {"contact_node", "kinematics_node"},
    topics.GRASP_JOINT_STATES: {"kinematics_node", "grasp_node"},
    topics.CONTACTS: {"grasp_node"},
}
#: The node publishing each expected output (/grasp/wrench/palm only appears when the palm touches).
PUBLISHER = {topics.FOLD: "cable_node", topics.JOINT_STATES: "cable_node", topics.FINGERTIPS: "kinematics_node",
             topics.GRASP_FINGERTIPS: "kinematics_node",
             topics.GRASP_JOINT_STATES: "contact_node", topics.CONTACTS: "contact_node"}


def graph_ready(node, recorded: Sequence[str], recorder: str = "bag_recorder") -> list[str]:
    """What is still missing for a lossless run, by node name ([] = every path is connected)."""
    missing = []
    for t in sorted(set(recorded) | set(DOWNSTREAM)):
        need = set(DOWNSTREAM.get(t, set())) | ({recorder} if t in recorded else set())
        have = {i.node_name for i in node.get_subscriptions_info_by_topic(t)}
        if need - have:
            missing.append(f"{t} (no subscription of {', '.join(sorted(need - have))})")
        if t in EXPECTED_TOPICS and t != topics.finger_wrench("palm"):
            pub = PUBLISHER.get(t, "grasp_node")
            if pub not in {i.node_name for i in node.get_publishers_info_by_topic(t)}:
                missing.append(f"{t} (no publisher {pub})")
    return missing


def wait_ready(node, recorded: Sequence[str], procs: Mapping[str, object], timeout: float = 60.0,
               recorder: str = "bag_recorder", settle: float = 2.0) -> None:
    """Wait until every suite topic is connected (graph), then a little for the data paths to match.

    ``procs``: name -> process with ``alive()``, ``log()`` and ``proc`` (fail early when one died).
    """
    deadline = time.monotonic() + timeout
    while True:
        missing = graph_ready(node, recorded, recorder)
        if not missing:
            break
        for p in procs.values():
            if not p.alive():
                raise RuntimeError(f"{p.name} exited with {p.proc.returncode}:\n{p.log()[-3000:]}")
        if time.monotonic() > deadline:
            raise RuntimeError(f"suite not connected after {timeout:g} s: {'; '.join(missing)}")
        time.sleep(0.05)
    time.sleep(settle)  # the graph is seen before the DDS data paths are matched (0.5 s lost 18 messages at load 5)


# ---------------------------------------------------------------------------- the run


def _hand_made_inputs() -> dict[str, object]:
    """Examples of the inputs the run does not publish (they would change the object)."""
    import trimesh
    from geometry_msgs.msg import Point, PoseStamped
    from shape_msgs.msg import Mesh, MeshTriangle
    from std_msgs.msg import Float64

    pose = PoseStamped()
    pose.header.frame_id = topics.PALM_FRAME
    cfg = node_parameters("contact_node", REPO / "config" / "handgrasp.yaml")
    pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in cfg["position"])
    o = pose.pose.orientation  # the configured rpy as the message's (x, y, z, w) quaternion
    o.x, o.y, o.z, o.w = quat_to_xyzw(quat_from_rpy([float(v) for v in cfg["orientation_rpy"]]))
    box = trimesh.creation.box(extents=(0.04, 0.06, 0.04))
    mesh = Mesh(vertices=[Point(x=float(a), y=float(b), z=float(c)) for a, b, c in box.vertices],
                triangles=[MeshTriangle(vertex_indices=[int(i) for i in f]) for f in box.faces])
    return {topics.CABLE_EXCURSION: Float64(data=0.01), topics.OBJECT_POSE: pose, topics.OBJECT_MESH: mesh}


def run(out: Path, logs: Path, force: bool = False) -> dict[str, object]:
    """The whole generation; returns a summary (counts per topic, bag sizes)."""
    import rclpy
    from geometry_msgs.msg import PointStamped
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64

    from handgrasp_ros.bags import BagReader, BagWriter
    from handgrasp_ros.ros.msg_types import message_class
    from handgrasp_ros.ros.msg_yaml import message_to_dict
    bags = out / "bags"
    targets = {"wrist_ramp": bags / "wrist_ramp", "wrist_ramp_expected": bags / "wrist_ramp_expected"}
    existing = [p for p in targets.values() if p.exists()]
    if existing and not force:
        raise SystemExit(f"make_examples: {', '.join(map(str, existing))} exist: pass --force to replace the bags")
    work = Path(tempfile.mkdtemp(prefix="handgrasp_examples_"))
    full = work / "all"
    recorded = [t for t in sorted(topics.TOPIC_TYPES)]
    procs = start_suite(logs)
    procs["bag_recorder"] = start_recorder(full, recorded, logs)
    rclpy.init()
    node = rclpy.create_node("make_examples")
    try:
        pub = node.create_publisher(Float64, topics.WRIST_ANGLE, 1000)
        pub_ik = node.create_publisher(PointStamped, topics.ik_target(IK_FINGER), 10)
        wait_ready(node, [t for t in recorded if t in EXPECTED_TOPICS or t in INPUT_TOPICS], procs)
        values = ramp()
        t0 = time.monotonic()
        for i, v in enumerate(values):
            while time.monotonic() < t0 + i / RAMP_HZ:
                time.sleep(0.0005)
            pub.publish(Float64(data=v))
        time.sleep(1.0)
        target = PointStamped()
        target.header.frame_id = topics.PALM_FRAME
        target.header.stamp = node.get_clock().now().to_msg()
        target.point.x, target.point.y, target.point.z = IK_TARGET
        pub_ik.publish(target)
        time.sleep(1.5)
        for p in procs.values():
            if not p.alive():
                raise RuntimeError(f"{p.name} exited with {p.proc.returncode}:\n{p.log()[-3000:]}")
    finally:
        rc = procs.pop("bag_recorder").stop()
        for p in procs.values():
            p.stop()
        node.destroy_node()
        rclpy.try_shutdown()
    if rc != 0:
        raise RuntimeError(f"bag_recorder exited with {rc}; log in {logs}")

    # (b) the two small bags, copied from the full recording (raw CDR, log times, offered QoS)
    with BagReader(full) as reader:
        for path in existing:
            shutil.rmtree(path)
        bags.mkdir(parents=True, exist_ok=True)
        for key, wanted in (("wrist_ramp", INPUT_TOPICS), ("wrist_ramp_expected", EXPECTED_TOPICS)):
            with BagWriter(targets[key]) as w:
                for t in wanted:
                    if t in reader.topics:
                        w.add_topic(t, reader.topics[t].msgtype, reader.topics[t].qos)
                for m in reader.messages(set(wanted)):
                    w.write(m.topic, m.log_time_ns, m.data)
        counts = {t: i.count for t, i in reader.topics.items()}
        # (a) the YAML examples: the last message of every recorded topic
        last: dict[str, tuple[str, bytes]] = {}
        for m in reader.messages():
            last[m.topic] = (m.msgtype, m.data)
    n_in = counts.get(topics.WRIST_ANGLE, 0)
    # one message per input on every output topic; a topic the run does not use (the palm's
    # wrench without palm contacts) is absent. A short count is a message the recorder missed.
    want: dict[str, int] = {}
    short = {t: counts[t] for t in EXPECTED_TOPICS if t in counts and counts[t] != want.get(t, RAMP_N)}
    if n_in != RAMP_N or counts.get(topics.VERDICT, 0) != RAMP_N or short:
        raise RuntimeError(f"incomplete run: {n_in} wrist angles and {counts.get(topics.VERDICT, 0)} verdicts "
                           f"recorded, {RAMP_N} expected; other short topics {short} (see {logs})")
    examples: dict[str, tuple[str, object]] = {}
    for t, (msgtype, data) in last.items():
        if t == topics.ROBOT_DESCRIPTION:
            continue  # the URDF: see urdf/raptor_hand.urdf
        examples[t] = (msgtype, deserialize_message(data, message_class(msgtype)))
    for t, msg in _hand_made_inputs().items():
        examples.setdefault(t, (topics.TOPIC_TYPES[t], msg))
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.yaml"):
        old.unlink()
    index = {}
    for t in sorted(examples):
        msgtype, msg = examples[t]
        name = file_name(t)
        (out / name).write_text(yaml.safe_dump(message_to_dict(msg), sort_keys=False, default_flow_style=None, width=120))
        index[name] = {"topic": t, "type": msgtype}
    (out / "index.yaml").write_text(yaml.safe_dump(index, sort_keys=True))
    shutil.rmtree(work, ignore_errors=True)
    sizes = {k: sum(f.stat().st_size for f in p.rglob("*") if f.is_file()) for k, p in targets.items()}
    return {"counts": counts, "examples": len(index), "bag_bytes": sizes}


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m handgrasp_ros.tools.make_examples", description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=REPO / "msg_examples", help="output folder (default: msg_examples)")
    ap.add_argument("--logs", type=Path, default=None, help="node logs (default: a temporary folder)")
    ap.add_argument("--force", action="store_true", help="replace existing example bags")
    args = ap.parse_args(argv)
    logs = args.logs or Path(tempfile.mkdtemp(prefix="handgrasp_examples_logs_"))
    summary = run(args.out, logs, force=args.force)
    print(f"make_examples: {summary['examples']} YAML examples and 2 bags in {args.out} "
          f"(wrist_ramp {summary['bag_bytes']['wrist_ramp'] / 1024:.0f} KiB, wrist_ramp_expected "
          f"{summary['bag_bytes']['wrist_ramp_expected'] / 1024:.0f} KiB); node logs in {logs}")
    for t, n in sorted(summary["counts"].items()):
        print(f"  {t}: {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
