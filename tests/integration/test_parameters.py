"""Parameters, the shared configuration and the results' meaning, over DDS against the node executables.

Parameters are set as another program would: through each node's SetParameters /
GetParameters services from the test's own rclpy node.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Bool, Float64

from handgrasp_ros import topics
from handgrasp_ros.contacts import close_hand
from handgrasp_ros.evaluation import evaluate_grasp
from handgrasp_ros.objects import load_object
from handgrasp_ros.resources import node_parameters
from handgrasp_ros.ros.joint_state_msg import make_joint_state
from handgrasp_ros.settings import GraspSettings
from handgrasp_ros.tools.service_call import call_until_answered

FINGERS = ("thumb", "index", "middle", "ring", "pinky")
G = 9.80665


@pytest.fixture
def shared(repo):
    return repo / "config" / "handgrasp.yaml"


def _call(listener, srv_type, service: str, request, timeout: float = 30.0):
    """Call the (idempotent) parameter ``service`` and return its response, the request sent again
    while unanswered (a grasp_node started a moment earlier never answered a single request, once
    under load: see :mod:`handgrasp_ros.tools.service_call`)."""
    client = listener.create_client(srv_type, service)
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {service} did not appear")
        return call_until_answered(client, request, timeout)
    finally:
        listener.destroy(client)


def set_param(listener, node: str, name: str, value):
    """SetParameters on ``node``: the SetParametersResult."""
    req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    return _call(listener, SetParameters, f"/{node}/set_parameters", req).results[0]


def get_params(listener, node: str, *names: str) -> dict:
    res = _call(listener, GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=list(names)))
    return {n: parameter_value_to_python(v) for n, v in zip(names, res.values)}


def _values(msg: DiagnosticArray) -> dict[str, str]:
    return {kv.key: kv.value for kv in msg.status[0].values}


def _wrench(m: WrenchStamped) -> np.ndarray:
    f, t = m.wrench.force, m.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


def _ns(stamp) -> int:
    return stamp.sec * 10**9 + stamp.nanosec


class Driver:
    """Publishes the closed hand's joint state (fresh stamps) until a verdict newer than a mark arrives."""

    def __init__(self, listener, kin, procs):
        self.listener, self.kin, self.procs = listener, kin, procs
        self.pub = listener.publisher(topics.JOINT_STATES, JointState)
        listener.wait_for_subscribers(topics.JOINT_STATES)

    def verdict_after_now(self, timeout: float = 30.0) -> DiagnosticArray:
        t0 = self.listener.node.get_clock().now().nanoseconds
        deadline = time.monotonic() + timeout
        while True:
            stamp = self.listener.node.get_clock().now().to_msg()
            self.pub.publish(make_joint_state(self.kin.joint_names, self.kin.angles_from_folds(1.0), stamp))
            time.sleep(0.15)
            newer = [v for v in self.listener.get(topics.VERDICT) if _ns(v.header.stamp) > t0]
            if newer:
                return newer[-1]
            for p in self.procs:
                assert p.alive(), p.log()[-3000:]
            assert time.monotonic() < deadline, "no verdict after the change"

    def at_stamp(self, topic: str, stamp):
        msgs = self.listener.wait_for(topic, lambda ms: any(m.header.stamp == stamp for m in ms), procs=self.procs)
        return [m for m in msgs if m.header.stamp == stamp][-1]


def _subscribe_results(listener):
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    listener.subscribe(topics.CABLE_TENSION, Float64)
    listener.subscribe(topics.WRENCH_NET, WrenchStamped)
    for f in FINGERS:
        listener.subscribe(topics.finger_wrench(f), WrenchStamped)


def test_grasp_parameters_apply_at_run_time_and_cannot_hold_has_one_meaning(start_node, listener, kin, shared):
    """Default set-up holds; mu 0.1 (no equilibrium) and a 20 N limit (over the limit) both give
    the one "cannot hold": zero wrenches, NaN tension; bad values and read-only ones are refused."""
    contact = start_node("contact_node", params_file=shared)
    grasp = start_node("grasp_node", params_file=shared)
    procs = [contact, grasp]
    _subscribe_results(listener)
    listener.wait_for_publishers(topics.VERDICT, topics.CABLE_TENSION, topics.WRENCH_NET,
                                 *(topics.finger_wrench(f) for f in FINGERS))
    drive = Driver(listener, kin, procs)

    # The core on the shipped configuration: the default cup holds within the limit.
    cfg = node_parameters("grasp_node", shared)
    obj = load_object({k: cfg[k] for k in ("shape", "radius", "length", "mass", "density", "position", "orientation_rpy")})
    core = evaluate_grasp(kin, obj, GraspSettings(gravity_direction=tuple(cfg["gravity_direction"]), mu=cfg["mu"])).result
    assert core.holds and core.tension.total_N < 0.2 * 200.0

    v = drive.verdict_after_now()
    kv = _values(v)
    assert kv["holds"] == "true" and kv["reason_code"] == "ok", kv
    assert float(kv["cable_tension_N"]) == pytest.approx(core.tension.total_N, rel=1e-3)
    assert float(kv["required_cable_tension_N"]) == float(kv["cable_tension_N"])
    net = _wrench(drive.at_stamp(topics.WRENCH_NET, v.header.stamp))
    np.testing.assert_allclose(net[:3], -np.asarray(cfg["gravity_direction"]) * 0.2 * G, atol=1e-4)
    tensions = listener.wait_for(topics.CABLE_TENSION, lambda m: len(m) > 0, procs=procs)
    assert tensions[-1].data == pytest.approx(core.tension.total_N, rel=1e-3)

    # Bad values: refused with the reason; read-only ones say why.
    for name, value, why in [("mu", float("nan"), "finite"), ("mu", -1.0, ">= 0"), ("cone_facets", 2, ">= 3"),
                             ("gravity_direction", [0.0, 0.0, 0.0], "non-zero"),
                             ("epsilon", "bogus", "one of"), ("contact_model", "bogus", "one of"),
                             ("fatigue_free_fraction", 1.5, "<= 1"),
                             ("hand_config", "/tmp/x.yaml", "read-only"),
                             ("mass", 1.0, "owned by /contact_node"), ("object_source", "", "read-only")]:
        r = set_param(listener, "grasp_node", name, value)
        assert not r.successful and why in r.reason, (name, value, r.reason)
    assert grasp.alive()

    # mu 0.1: the next verdict cannot hold (gravity not resistible); wrenches zero, tension NaN.
    assert set_param(listener, "grasp_node", "mu", 0.1).successful
    v = drive.verdict_after_now()
    kv = _values(v)
    assert (kv["holds"], kv["reason_code"]) == ("false", "gravity_not_resistible"), kv
    assert math.isnan(float(kv["cable_tension_N"])) and math.isnan(float(kv["required_cable_tension_N"]))
    for topic in [topics.finger_wrench(f) for f in FINGERS] + [topics.WRENCH_NET]:
        w = _wrench(drive.at_stamp(topic, v.header.stamp))
        assert np.all(np.isfinite(w)) and np.all(w == 0.0), (topic, w)
    assert math.isnan(listener.get(topics.CABLE_TENSION)[-1].data)

    # Back to mu 0.5 with a 20 N limit: over the limit, the same meaning; the verdict keeps the need.
    assert set_param(listener, "grasp_node", "mu", 0.5).successful
    assert set_param(listener, "grasp_node", "wearer_max_cable_force_N", 100.0).successful
    v = drive.verdict_after_now()
    kv = _values(v)
    assert (kv["holds"], kv["reason_code"]) == ("false", "tension_over_limit"), kv
    assert math.isnan(float(kv["cable_tension_N"]))
    # the pyramid's "over the limit" is confirmed on the exact cone (issue 13), which needs less
    over = evaluate_grasp(kin, obj, GraspSettings(gravity_direction=tuple(cfg["gravity_direction"]), mu=cfg["mu"],
                                                  wearer_max_cable_force_N=100.0)).result
    assert over.cone_decided == "exact" and kv["cone_decided"] == "exact"
    assert float(kv["required_cable_tension_N"]) == pytest.approx(over.tension.total_N, rel=1e-3)
    assert np.all(_wrench(drive.at_stamp(topics.WRENCH_NET, v.header.stamp)) == 0.0)
    assert math.isnan(listener.get(topics.CABLE_TENSION)[-1].data)

    # Latched /grasp/force_closure keeps the latest value only: a late subscriber with depth 10 gets 1.
    got: list = []
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sub = listener.create_subscription(Bool, topics.FORCE_CLOSURE, got.append, qos)
    deadline = time.monotonic() + 10
    while not got and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    listener.destroy(sub)
    assert len(got) == 1 and got[0].data is True, got
    assert "parameters applied: mu = 0.1" in grasp.log()


def test_object_set_on_contact_node_reaches_every_node(start_node, listener, kin, shared, tmp_path):
    contact = start_node("contact_node", params_file=shared)
    grasp = start_node("grasp_node", params_file=shared)
    rerun = start_node("rerun_node", f"save:={tmp_path / 'o.rrd'}", params_file=shared)
    planner = start_node("grasp_planner_node", params_file=shared)
    procs = [contact, grasp, rerun, planner]
    _subscribe_results(listener)
    listener.subscribe(topics.CONTACTS, PointCloud2)
    listener.wait_for_publishers(topics.VERDICT, topics.CONTACTS)
    drive = Driver(listener, kin, procs)
    assert _values(drive.verdict_after_now())["mass_kg"] == "0.2"

    # Refused in contact_node too when it does not load (the old object stays).
    r = set_param(listener, "contact_node", "shape", "bogus")
    assert not r.successful and "one of" in r.reason
    # The one place: contact_node's parameters. grasp_node and rerun_node follow.
    assert set_param(listener, "contact_node", "mass", 0.5).successful
    deadline = time.monotonic() + 20
    while not all(get_params(listener, n, "mass")["mass"] == 0.5
                  for n in ("grasp_node", "rerun_node", "grasp_planner_node")):
        assert time.monotonic() < deadline, (grasp.log()[-2000:], rerun.log()[-2000:], planner.log()[-2000:])
        time.sleep(0.1)
    v = drive.verdict_after_now()
    kv = _values(v)
    obj = load_object({**{k: node_parameters("contact_node", shared)[k] for k in
                          ("shape", "radius", "length", "density", "position", "orientation_rpy")}, "mass": 0.5})
    core = evaluate_grasp(kin, obj, GraspSettings(gravity_direction=(0.0, -1.0, 0.0), mu=0.5)).result
    assert kv["mass_kg"] == "0.5" and kv["reason_code"] == core.reason_code.value == "tension_over_limit"
    assert float(kv["required_cable_tension_N"]) == pytest.approx(core.tension.total_N, rel=1e-3)

    # A moved object: contacts change in contact_node and grasp_node balances about the new centroid.
    new_pos = [0.05, 0.0, -0.06]
    assert set_param(listener, "contact_node", "position", new_pos).successful
    v = drive.verdict_after_now()
    moved = load_object({**{k: node_parameters("contact_node", shared)[k] for k in
                            ("shape", "radius", "length", "orientation_rpy")}, "mass": 0.5, "position": new_pos})
    ref = close_hand(kin, moved)
    cloud = drive.at_stamp(topics.CONTACTS, v.header.stamp)
    assert cloud.width == len(ref.contacts_at(1.0))
    assert get_params(listener, "grasp_node", "position")["position"] == new_pos

    # A grasp_node started after the change copies the owner's object at start-up.
    grasp.stop()
    late = start_node("grasp_node", params_file=shared)
    procs[1] = late
    deadline = time.monotonic() + 20
    while get_params(listener, "grasp_node", "mass")["mass"] != 0.5:
        assert time.monotonic() < deadline, late.log()[-2000:]
        time.sleep(0.1)
    assert "object from /contact_node: revision 2, id" in late.log()  # mass, then position


def test_cable_contact_kinematics_rerun_parameters(start_node, listener, kin, shared, tmp_path):
    cable = start_node("cable_node", params_file=shared)
    contact = start_node("contact_node", params_file=shared)
    kinem = start_node("kinematics_node", params_file=shared)
    rerun = start_node("rerun_node", f"save:={tmp_path / 'p.rrd'}", params_file=shared)
    procs = [cable, contact, kinem, rerun]
    for node, name, value, why in [
        ("cable_node", "rate_hz", -1.0, "> 0"), ("cable_node", "profile", "bogus", "one of"),
        ("cable_node", "profile_amplitude", 2.0, "<= 1"), ("cable_node", "initial_fold", 0.5, "read-only"),
        ("contact_node", "mode", "bogus", "one of"), ("contact_node", "s_max", -1.0, "> 0"),
        ("contact_node", "radius", float("nan"), "finite"), ("contact_node", "position", [0.0, 0.0], "3 elements"),
        ("kinematics_node", "fabrik_max_iterations", 0, ">= 1"), ("kinematics_node", "fabrik_tolerance", float("nan"), "finite"),
        ("rerun_node", "save", "/tmp/other.rrd", "read-only"), ("rerun_node", "cone_facets", 2, ">= 3"),
        ("rerun_node", "shape", "box", "owned by /contact_node"),
    ]:
        r = set_param(listener, node, name, value)
        assert not r.successful and why in r.reason, (node, name, value, r.reason)

    # cable_node: a profile set at run time drives the fold (hold at amplitude 0.5).
    listener.subscribe(topics.FOLD, Float64)
    listener.subscribe(topics.GRASP_JOINT_STATES, JointState)
    listener.subscribe(topics.CONTACTS, PointCloud2)
    listener.wait_for_publishers(topics.FOLD, topics.CONTACTS)
    assert set_param(listener, "cable_node", "profile_amplitude", 0.5).successful
    assert set_param(listener, "cable_node", "profile", "hold").successful
    listener.clear(topics.FOLD)
    listener.wait_for(topics.FOLD, lambda m: len(m) >= 5 and all(x.data == 0.5 for x in m[-5:]), procs=procs)

    # contact_node: s_max 0.2 searches contacts up to fold 0.2 only: the thumb alone (it touches at ~0.023).
    ref = close_hand(kin, load_object({k: node_parameters("contact_node", shared)[k] for k in
                                       ("shape", "radius", "length", "mass", "position", "orientation_rpy")}), s_max=0.2)
    expected = len(ref.contacts_at(0.5))
    assert 0 < expected < 5
    listener.wait_for(topics.CONTACTS, lambda m: len(m) > 0 and m[-1].width == 5, procs=procs)
    assert set_param(listener, "contact_node", "s_max", 0.2).successful
    listener.clear(topics.CONTACTS)
    listener.wait_for(topics.CONTACTS, lambda m: len(m) >= 3 and all(x.width == expected for x in m[-3:]), procs=procs)

    # kinematics_node: the iteration cap applies to the next IK target.
    from geometry_msgs.msg import PointStamped

    assert set_param(listener, "kinematics_node", "fabrik_max_iterations", 1).successful
    pub = listener.publisher(topics.ik_target("index"), PointStamped)
    listener.wait_for_subscribers(topics.ik_target("index"))
    target = PointStamped()
    target.header.frame_id = "palm"
    target.point.x, target.point.z = 0.09, -0.04
    deadline = time.monotonic() + 20
    while "IK index" not in kinem.log():
        pub.publish(target)
        time.sleep(0.2)
        assert time.monotonic() < deadline, kinem.log()[-2000:]
    assert ", 1 iterations" in kinem.log()
    assert set_param(listener, "rerun_node", "mu", 0.2).successful
    assert get_params(listener, "rerun_node", "mu")["mu"] == 0.2


def test_every_node_starts_with_the_shared_params_file(start_node, listener, kin, shared, tmp_path):
    """The one params file covers all eight nodes (the bag nodes take their bag / output on the command line)."""
    values = {n: node_parameters(n, shared) for n in ("cable_node", "kinematics_node", "contact_node", "grasp_node",
                                                       "rerun_node", "bag_recorder", "bag_player",
                                                       "grasp_planner_node")}
    bag = tmp_path / "shared_bag"
    names = {"cable_node": "rate_hz", "kinematics_node": "fabrik_max_iterations", "contact_node": "mode",
             "grasp_node": "epsilon", "rerun_node": "grpc_port", "bag_recorder": "chunk_kib",
             "grasp_planner_node": "budget"}
    procs = {n: start_node(n, params_file=shared) for n in ("cable_node", "kinematics_node", "contact_node", "grasp_node",
                                                            "grasp_planner_node")}
    procs["rerun_node"] = start_node("rerun_node", f"save:={tmp_path / 's.rrd'}", params_file=shared)
    procs["bag_recorder"] = start_node("bag_recorder", f"output:={bag}", params_file=shared)
    assert f"writing {tmp_path / 's.rrd'}" in procs["rerun_node"].log()  # -p after the file wins
    for n, name in names.items():
        assert procs[n].alive(), procs[n].log()[-2000:]
        assert get_params(listener, n, name)[name] == values[n][name], n
    listener.subscribe(topics.JOINT_STATES, JointState)
    listener.wait_for(topics.JOINT_STATES, lambda m: len(m) >= 100, procs=list(procs.values()))
    for n, p in procs.items():
        assert p.stop() == 0, (n, p.log()[-2000:])
        assert "Traceback" not in p.log(), n
    # bag_player with the same file plays what the recorder wrote, then exits 0.
    player = start_node("bag_player", f"bag:={bag}", params_file=shared, wait=False)
    assert bag.is_dir()
    player.proc.wait(60)
    assert player.proc.returncode == 0, player.log()[-2000:]
    assert "bag_player:" in player.log()
    # A per-node params file (the rerun_node.yaml of the report) works too.
    own = tmp_path / "rerun_node.yaml"
    own.write_text(yaml.safe_dump({"rerun_node": {"ros__parameters": {"save": str(tmp_path / "own.rrd"), "mu": 0.4}}}))
    rerun = start_node("rerun_node", params_file=own)
    assert rerun.alive() and get_params(listener, "rerun_node", "mu")["mu"] == 0.4, rerun.log()[-2000:]
    assert "writing" in rerun.log()
    assert rerun.stop() == 0


def test_without_a_params_file_the_nodes_close_on_the_default_cup(start_node, listener, kin, repo):
    """``ros2 run`` with no params file: the code defaults are the shipped configuration."""
    contact = start_node("contact_node")
    grasp = start_node("grasp_node")
    _subscribe_results(listener)
    listener.subscribe(topics.CONTACTS, PointCloud2)
    listener.wait_for_publishers(topics.VERDICT, topics.CONTACTS)
    drive = Driver(listener, kin, [contact, grasp])
    cfg = node_parameters("contact_node", repo / "config" / "handgrasp.yaml")
    ref = close_hand(kin, load_object({k: cfg[k] for k in ("shape", "radius", "length", "mass", "position",
                                                            "orientation_rpy")}))
    v = drive.verdict_after_now()
    assert drive.at_stamp(topics.CONTACTS, v.header.stamp).width == len(ref.contacts_at(1.0)) == 5
    kv = _values(v)
    assert kv["holds"] == "true" and kv["force_closure"] == "true" and kv["mass_kg"] == "0.2", kv
