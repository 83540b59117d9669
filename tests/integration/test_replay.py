"""Replay msg_examples/bags/wrist_ramp through the node suite (colcon install, one process per node).

bag_player plays the input bag, the four suite nodes run as separate processes, bag_recorder
records the outputs, and ``handgrasp_ros.bags.compare`` compares them with
msg_examples/bags/wrist_ramp_expected: header stamps are fresh at every replay (cable_node's
clock), so messages are matched by stamp rank (the k-th input's outputs) or by order, with
numeric tolerances. cable_node runs with rate_hz 0.01 (its timer fires once per 100 s): every
output is the answer to one input. The same suite processes serve the nominal, determinism
and robustness replays; the changed-constant check (mu 0.4) gets its own suite.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray

from handgrasp_ros import topics
from handgrasp_ros.bags import BagReader, BagWriter, default_qos
from handgrasp_ros.bags.compare import compare_bags
from handgrasp_ros.bags.typedefs import typestore
from handgrasp_ros.tools.make_examples import EXPECTED_TOPICS, REPLAY_RATE_HZ, wait_ready
from tests.integration.ros_harness import NodeProcess

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "msg_examples"
INPUT_BAG = EXAMPLES / "bags" / "wrist_ramp"
EXPECTED_BAG = EXAMPLES / "bags" / "wrist_ramp_expected"
N_INPUTS = 201
#: Replays run at the recorded speed (1x), as the expected bag was made (bench/bench_replay.py
#: measures faster rates).
RATE = 1.0
#: The suite keeps running between replays: the recorder gets /grasp/force_closure's latched last
#: value from the previous replay; messages logged before the first /hand/joint_states are left out.
SINCE = topics.JOINT_STATES
GRASP_TOPICS = {topics.CABLE_TENSION, topics.FORCE_CLOSURE, topics.VERDICT, topics.WRENCH_NET,
                *(topics.finger_wrench(f) for f in topics.FINGERS + ("palm",))}


def _params_file(path: Path, params: dict) -> Path:
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": params}}))
    return path


def _start_suite(install: Path, env: dict, tmp: Path, grasp_overrides: dict | None = None) -> dict[str, NodeProcess]:
    share = install / "handgrasp_ros" / "share" / "handgrasp_ros" / "config"
    procs = {"cable_node": NodeProcess.start(install, "cable_node", env, (f"rate_hz:={REPLAY_RATE_HZ}",)),
             "kinematics_node": NodeProcess.start(install, "kinematics_node", env),
             "contact_node": NodeProcess.start(install, "contact_node", env, params_file=share / "handgrasp.yaml")}
    grasp_file = share / "handgrasp.yaml"
    if grasp_overrides:
        cfg = yaml.safe_load(grasp_file.read_text())
        cfg["grasp_node"]["ros__parameters"].update(grasp_overrides)
        grasp_file = tmp / "grasp_node_changed.yaml"
        grasp_file.write_text(yaml.safe_dump(cfg))
    procs["grasp_node"] = NodeProcess.start(install, "grasp_node", env, params_file=grasp_file)
    for p in procs.values():
        p.wait_started()
    return procs


def _stop_all(procs: dict[str, NodeProcess]) -> None:
    for p in procs.values():  # SIGINT to all first: they shut down side by side
        p.interrupt()
    for p in procs.values():
        p.stop()


def replay(install: Path, env: dict, listener, procs: dict[str, NodeProcess], bag: Path, out: Path,
           n_expected: int = N_INPUTS, rate: float = RATE, remap: list[str] | None = None, timeout: float = 30.0) -> Path:
    """Play ``bag`` into the running suite, record the outputs into ``out``; returns ``out``."""
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    listener.wait_for_publishers(topics.VERDICT, settle=0)  # this reader matched grasp_node (wait_ready settles)
    listener.clear(topics.VERDICT)
    rec = NodeProcess.start(install, "bag_recorder", env, params_file=_params_file(
        out.parent / f"{out.name}_recorder.yaml", {"output": str(out), "topics": list(EXPECTED_TOPICS),
                                                   "discovery_period": 0.2}))
    try:
        wait_ready(listener.node, EXPECTED_TOPICS, {**procs, "bag_recorder": rec}, timeout=60, settle=2.0)
        player = NodeProcess.start(install, "bag_player", env, params_file=_params_file(
            out.parent / f"{out.name}_player.yaml", {"bag": str(bag), "rate": rate, "wait_for_subscribers": 1,
                                                     **({"remap": remap} if remap else {})}))
        assert player.proc.wait(timeout) == 0, player.log()
        (out.parent / f"{out.name}_player.log").write_text(player.log())
        deadline = time.monotonic() + timeout
        while len(listener.get(topics.VERDICT)) < n_expected and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)
        for p in procs.values():
            assert p.alive(), f"{p.name} died:\n{p.log()[-3000:]}"
        got = len(listener.get(topics.VERDICT))
        assert got >= n_expected, (f"{got} of {n_expected} verdicts; player:\n{player.log()[-1500:]}\n"
                                   + "\n".join(f"{n}:\n{p.log()[-1500:]}" for n, p in procs.items()))
    finally:
        assert rec.stop(timeout=20) == 0, rec.log()
    return out


@pytest.fixture(scope="module")
def suite(colcon_install, ros_env, tmp_path_factory):
    procs = _start_suite(colcon_install, ros_env, tmp_path_factory.mktemp("suite"))
    yield procs
    _stop_all(procs)


def _ramp_messages():
    with BagReader(INPUT_BAG) as r:
        return list(r.messages()), r.topics[topics.WRIST_ANGLE].qos


def _f64(v: float) -> bytes:
    store = typestore()
    return bytes(store.serialize_cdr(store.types["std_msgs/msg/Float64"](data=v), "std_msgs/msg/Float64"))


def _assert_equal(report) -> None:
    assert report.equal, "\n".join(report.lines()[:40])
    assert report.counts[topics.JOINT_STATES] == (N_INPUTS, N_INPUTS)
    assert report.counts[topics.FINGERTIPS] == (N_INPUTS, N_INPUTS)
    assert report.counts[topics.GRASP_FINGERTIPS] == (N_INPUTS, N_INPUTS)


# ---------------------------------------------------------------------------- the examples


def test_examples_are_complete_and_parse(repo):
    from handgrasp_ros.ros.msg_types import message_class
    from handgrasp_ros.ros.msg_yaml import message_from_dict

    index = yaml.safe_load((EXAMPLES / "index.yaml").read_text())
    files = {p.name for p in EXAMPLES.glob("*.yaml")} - {"index.yaml"}
    assert set(index) == files
    covered = {e["topic"] for e in index.values()}
    # the planner's results are not part of the pipeline run the examples come from
    planner = {topics.PLAN_POSES, topics.PLAN_SCORES, topics.PLAN_VERDICTS, topics.PLAN_JOINT_STATES}
    # nor is the palm's wrench: the ramp's grasp has no palm contact; nor the owner's mesh: the
    # ramp's object is the parameters' (its example is /grasp/object's)
    wanted = (set(topics.TOPIC_TYPES) - {topics.ROBOT_DESCRIPTION, topics.finger_wrench("palm"),
                                         topics.OWNER_OBJECT_MESH} - planner
              - {topics.ik_target(f) for f in topics.FINGERS if f != "index"})
    assert covered == wanted, covered ^ wanted
    for name, entry in index.items():
        assert entry["type"] == topics.TOPIC_TYPES[entry["topic"]]
        msg = message_from_dict(message_class(entry["type"]), yaml.safe_load((EXAMPLES / name).read_text()))
        assert type(msg).__name__ == entry["type"].split("/")[-1]
    size = sum(f.stat().st_size for f in (EXAMPLES / "bags").rglob("*") if f.is_file())
    assert size < 2 * 1024 * 1024
    # the output examples are real outputs: the last message of the expected bag
    store = typestore()
    with BagReader(EXPECTED_BAG) as r:
        last = {m.topic: m for m in r.messages()}
    tension = store.deserialize_cdr(last[topics.CABLE_TENSION].data, "std_msgs/msg/Float64").data
    assert yaml.safe_load((EXAMPLES / "grasp_cable_tension.yaml").read_text())["data"] == tension


# ---------------------------------------------------------------------------- replay = expected


def test_replay_reproduces_the_expected_outputs_twice(colcon_install, ros_env, listener, suite, tmp_path):
    first = replay(colcon_install, ros_env, listener, suite, INPUT_BAG, tmp_path / "run1")
    _assert_equal(compare_bags(first, EXPECTED_BAG, since_first=SINCE))
    second = replay(colcon_install, ros_env, listener, suite, INPUT_BAG, tmp_path / "run2")
    _assert_equal(compare_bags(second, EXPECTED_BAG, since_first=SINCE))
    _assert_equal(compare_bags(second, first, since_first=SINCE))  # determinism: the same input, the same outputs
    cli = subprocess.run([sys.executable, "-m", "handgrasp_ros.bags.compare", str(second), str(EXPECTED_BAG),
                          "--since-first", SINCE],
                         cwd=REPO, capture_output=True, text=True, timeout=60)
    assert cli.returncode == 0 and cli.stdout == "", cli.stdout + cli.stderr


def test_a_changed_physics_constant_fails_the_comparison(colcon_install, ros_env, listener, suite, tmp_path):
    _stop_all(suite)  # one suite at a time on the DDS domain
    procs = _start_suite(colcon_install, ros_env, tmp_path, grasp_overrides={"mu": 0.4})
    try:
        out = replay(colcon_install, ros_env, listener, procs, INPUT_BAG, tmp_path / "mu04")
    finally:
        _stop_all(procs)
        suite.update(_start_suite(colcon_install, ros_env, tmp_path))
    report = compare_bags(out, EXPECTED_BAG)
    assert not report.equal
    bad = report.topics_with_mismatches()
    assert topics.CABLE_TENSION in bad and topics.VERDICT in bad and bad <= GRASP_TOPICS, bad
    # the hand, its contacts and the counts are untouched: only the grasp forces moved
    assert all(report.counts[t] == (N_INPUTS, N_INPUTS) for t in GRASP_TOPICS - {topics.finger_wrench("palm")})
    assert any(m.topic == topics.CABLE_TENSION and "tol 1e-05" in m.detail for m in report.mismatches)
    cli = subprocess.run([sys.executable, "-m", "handgrasp_ros.bags.compare", str(out), str(EXPECTED_BAG)],
                         cwd=REPO, capture_output=True, text=True, timeout=60)
    assert cli.returncode == 1 and len(cli.stdout.splitlines()) == len(report.mismatches)
    assert cli.stdout.splitlines()[0].startswith("/grasp/")
    bad_input = subprocess.run([sys.executable, "-m", "handgrasp_ros.bags.compare", str(tmp_path / "nope"),
                                str(EXPECTED_BAG)], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert bad_input.returncode == 2 and "does not exist" in bad_input.stderr


# ---------------------------------------------------------------------------- robustness


def _ramp_with(path: Path, extra: dict[str, tuple[str, list]], every: int = 25) -> Path:
    """The input ramp plus, after every ``every``-th message, one bad message per extra topic.

    ``extra``: topic -> (type, list of CDR payloads used in turn).
    """
    msgs, qos = _ramp_messages()
    with BagWriter(path) as w:
        w.add_topic(topics.WRIST_ANGLE, "std_msgs/msg/Float64", qos)
        for t, (msgtype, _) in extra.items():
            if t != topics.WRIST_ANGLE:
                w.add_topic(t, msgtype, [default_qos()])
        k = 0
        for i, m in enumerate(msgs):
            w.write(m.topic, m.log_time_ns, m.data)
            if i % every == every // 2:
                for j, (t, (_, payloads)) in enumerate(extra.items()):
                    w.write(t, m.log_time_ns + 2_000_000 + j * 100_000, payloads[k % len(payloads)])
                k += 1
    return path


def test_nan_and_unphysical_wrist_angles_are_dropped_and_nothing_else(colcon_install, ros_env, listener, suite, tmp_path):
    bad = [_f64(math.nan), _f64(math.inf), _f64(-math.inf), _f64(7.0)]
    bag = _ramp_with(tmp_path / "nan_in", {topics.WRIST_ANGLE: ("std_msgs/msg/Float64", bad)})
    out = replay(colcon_install, ros_env, listener, suite, bag, tmp_path / "nan_out")
    _assert_equal(compare_bags(out, EXPECTED_BAG, since_first=SINCE))
    log = suite["cable_node"].log()
    assert "dropped wrist angle" in log, log[-2000:]


def test_undecodable_cdr_is_dropped_and_nothing_else(colcon_install, ros_env, listener, suite, tmp_path):
    garbage = [b"\x00\x01\x00\x00\xde\xad", b"\x00\x01", b"", b"\xff" * 3]
    bag = _ramp_with(tmp_path / "garbage_in", {topics.WRIST_ANGLE: ("std_msgs/msg/Float64", garbage)})
    # the core sees them as bad (the bag reads; those messages do not deserialise)
    store = typestore()
    undecodable = 0
    with BagReader(bag) as r:
        for m in r.messages():
            try:
                store.deserialize_cdr(m.data, m.msgtype)
            except Exception:
                undecodable += 1
    assert undecodable == 8
    out = replay(colcon_install, ros_env, listener, suite, bag, tmp_path / "garbage_out")
    _assert_equal(compare_bags(out, EXPECTED_BAG, since_first=SINCE))
    log = (tmp_path / "garbage_out_player.log").read_text()
    assert "dropped undecodable /hand/wrist_angle" in log and "is not valid CDR" in log, log
    assert "dropped 8 undecodable" in log, log


def _foreign_payloads() -> dict[str, tuple[str, list]]:
    store = typestore()
    T = store.types
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    import numpy as np

    js = []
    for i in range(3):
        header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=1000 + i, nanosec=0), frame_id="base_link")
        js.append(bytes(store.serialize_cdr(T["sensor_msgs/msg/JointState"](
            header=header, name=names, position=np.full(6, 0.1 * i), velocity=np.zeros(0), effort=np.zeros(0)),
            "sensor_msgs/msg/JointState")))
    twist = T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=0.2, y=0.0, z=0.0),
                                         angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.1))
    tf = T["tf2_msgs/msg/TFMessage"](transforms=[])
    return {"/joint_states": ("sensor_msgs/msg/JointState", js),
            "/cmd_vel": ("geometry_msgs/msg/Twist", [bytes(store.serialize_cdr(twist, "geometry_msgs/msg/Twist"))]),
            "/tf": ("tf2_msgs/msg/TFMessage", [bytes(store.serialize_cdr(tf, "tf2_msgs/msg/TFMessage"))])}


def test_another_robots_topics_are_dropped_and_nothing_else(colcon_install, ros_env, listener, suite, tmp_path):
    """Another robot's /joint_states (unknown joint names) played onto /hand/joint_states, /tf, /cmd_vel."""
    bag = _ramp_with(tmp_path / "foreign_in", _foreign_payloads())
    out = replay(colcon_install, ros_env, listener, suite, bag, tmp_path / "foreign_out",
                 remap=["/joint_states:=/hand/joint_states"])
    others = [t for t in EXPECTED_TOPICS if t != topics.JOINT_STATES]
    report = compare_bags(out, EXPECTED_BAG, topics=others, since_first=SINCE)
    assert report.equal, "\n".join(report.lines()[:40])
    assert report.counts[topics.FINGERTIPS] == (N_INPUTS, N_INPUTS)
    assert report.counts[topics.GRASP_FINGERTIPS] == (N_INPUTS, N_INPUTS)
    # /hand/joint_states holds the foreign messages too (they were published there): without them it is as expected
    store = typestore()
    filtered = tmp_path / "foreign_suite_only"
    n_foreign = 0
    with BagReader(out) as r, BagWriter(filtered) as w:
        w.add_topic(topics.JOINT_STATES, "sensor_msgs/msg/JointState", r.topics[topics.JOINT_STATES].qos)
        for m in r.messages({topics.JOINT_STATES}):
            if "elbow_joint" in store.deserialize_cdr(m.data, m.msgtype).name:
                n_foreign += 1
            else:
                w.write(m.topic, m.log_time_ns, m.data)
    assert n_foreign == 8
    assert compare_bags(filtered, EXPECTED_BAG, topics=[topics.JOINT_STATES]).equal
    assert "unknown joint names" in suite["kinematics_node"].log()
    assert "dropped joint state" in suite["contact_node"].log()
