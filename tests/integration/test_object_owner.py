"""One object in every node, whoever sets it; parameter events confirmed with the owner (issue 29).

Over DDS against the node executables: the pipeline cable_node -> contact_node -> grasp_node
(+ rerun_node, grasp_planner_node) driven by the wrist angle, the object set through every
way there is, and a forged parameter event.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, PoseStamped
from rcl_interfaces.msg import ParameterEvent
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_parameter_events
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from handgrasp_ros import topics
from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
from handgrasp_ros.objects import load_object
from handgrasp_ros.resources import node_parameters
from handgrasp_ros.tools.service_call import call_until_answered
from tests.integration.test_parameters import get_params, set_param

#: The reproducer's pose of issue 29 (the cup moved 20 mm along x, 8 mm up).
MOVED = ((0.065, 0.0, -0.052), (0.7071068, 0.0, 0.0, 0.7071068))  # position, quaternion x y z w
CUP_POSITION = [0.045, 0.0, -0.06]


def _values(v: DiagnosticArray) -> dict[str, str]:
    return {kv.key: kv.value for kv in v.status[0].values}


def _box_mesh() -> Mesh:
    """A 12-triangle box, 40 x 60 x 40 mm (object frame)."""
    import trimesh

    tm = trimesh.creation.box(extents=(0.04, 0.06, 0.04))
    assert len(tm.faces) == 12
    m = Mesh()
    m.vertices = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in tm.vertices]
    m.triangles = [MeshTriangle(vertex_indices=[int(i) for i in f]) for f in tm.faces]
    return m


class Wrist:
    """cable_node -> contact_node -> grasp_node (+ more), the wrist held at 1.0 rad."""

    def __init__(self, start_node, listener, shared, *more, grasp_args: tuple[str, ...] = ()):
        self.listener = listener
        self.procs = [start_node("cable_node", "rate_hz:=20.0", params_file=shared),
                      start_node("contact_node", params_file=shared),
                      start_node("grasp_node", *grasp_args, params_file=shared)]
        self.procs += [start_node(name, *args, params_file=shared) for name, *args in more]
        listener.subscribe(topics.VERDICT, DiagnosticArray)
        self.pose_pub = listener.publisher(topics.OBJECT_POSE, PoseStamped)
        self.mesh_pub = listener.publisher(topics.OBJECT_MESH, Mesh)
        wrist = listener.publisher(topics.WRIST_ANGLE, Float64)
        listener.wait_for_subscribers(topics.WRIST_ANGLE, topics.OBJECT_POSE, topics.OBJECT_MESH)
        listener.wait_for_publishers(topics.VERDICT)
        wrist.publish(Float64(data=1.0))  # cable_node repeats that fold at rate_hz

    def alive(self) -> None:
        for p in self.procs:
            assert p.alive(), f"{p.name} exited:\n{p.log()[-3000:]}"

    def verdict(self, predicate, timeout: float = 20.0) -> dict[str, str]:
        """The key-values of the first verdict received from now on that satisfies ``predicate``
        (the last one seen is in the failure message)."""
        n = len(self.listener.get(topics.VERDICT))
        deadline = time.monotonic() + timeout
        last = None
        while time.monotonic() < deadline:
            for v in self.listener.get(topics.VERDICT)[n:]:
                last = _values(v)
                if predicate(last):
                    return last
            n = len(self.listener.get(topics.VERDICT))
            self.alive()
            time.sleep(0.05)
        raise AssertionError(f"no such verdict within {timeout} s; the last one: {last}")


def _pose_msg() -> PoseStamped:
    """The reproducer's /grasp/object_pose (:data:`MOVED`, frame palm)."""
    m = PoseStamped()
    m.header.frame_id = topics.PALM_FRAME
    (m.pose.position.x, m.pose.position.y, m.pose.position.z), q = MOVED
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = q
    return m


def _identity(listener, node: str) -> tuple[int, str]:
    got = get_params(listener, node, "object_revision", "object_id")
    return int(got["object_revision"]), str(got["object_id"])


def _cup_reference(kin, shared):
    cfg = node_parameters("grasp_node", shared)
    cup = load_object({k: cfg[k] for k in ("shape", "radius", "length", "mass", "density", "position",
                                           "orientation_rpy")})
    settings = GraspSettings(gravity_direction=tuple(cfg["gravity_direction"]), mu=cfg["mu"])
    return cup, evaluate_grasp(kin, cup, settings).result, settings


def test_an_object_set_by_topic_is_undone_by_the_owners_parameters(start_node, listener, kin, repo, tmp_path):
    """Reproducer 1 of issue 29: /grasp/object_pose, then ``ros2 param set /contact_node position``
    gives the cup's verdict again (ok, 32.0 N at wrist 1.0 rad), not the topic's pose forever;
    the same after a 12-triangle box on /grasp/object. Every verdict names the owner's object
    (revision and digest), and rerun_node logs the same."""
    shared = repo / "config" / "handgrasp.yaml"
    run = Wrist(start_node, listener, shared, ("rerun_node", f"save:={tmp_path / 'o.rrd'}"))
    cup, ref, settings = _cup_reference(kin, shared)
    assert ref.holds and ref.tension.total_N == pytest.approx(32.0, abs=0.05)

    kv = run.verdict(lambda kv: kv["reason_code"] == "ok")
    assert float(kv["cable_tension_N"]) == pytest.approx(ref.tension.total_N, rel=1e-3)
    rev0, id0 = _identity(listener, "contact_node")
    assert id0 == cup.digest()  # the owner's digest is the core's, for the same description
    kv = run.verdict(lambda kv: kv["object_revision"] == str(rev0))
    assert kv["object_id"] == id0
    # rerun_node starts slower than the verdicts come: it must have read the owner once before
    # the first change, or it goes from its start-up values straight to a later revision
    _wait_identity(listener, "rerun_node", lambda got: got == (rev0, id0))

    # The topic's pose: the owner writes it into its parameters; every node moves the cup.
    run.pose_pub.publish(_pose_msg())
    kv = run.verdict(lambda kv: kv["reason_code"] == "tension_over_limit")
    pos = get_params(listener, "contact_node", "position")["position"]
    np.testing.assert_allclose(pos, MOVED[0], atol=1e-12)
    rev1, id1 = _identity(listener, "contact_node")
    assert rev1 == rev0 + 1 and id1 != id0
    assert (kv["object_revision"], kv["object_id"]) == (str(rev1), id1)
    assert get_params(listener, "grasp_node", "position")["position"] == pos

    # The owner's parameter set again: every node is back on the cup (issue 29: it stayed moved).
    assert set_param(listener, "contact_node", "position", CUP_POSITION).successful
    kv = run.verdict(lambda kv: kv["reason_code"] == "ok")
    assert float(kv["cable_tension_N"]) == pytest.approx(ref.tension.total_N, rel=1e-3)
    rev2, id2 = _identity(listener, "contact_node")
    # the cup at the parameters' position and the topic's orientation (1e-7 rad off pi/2), by content
    rpy = get_params(listener, "contact_node", "orientation_rpy")["orientation_rpy"]
    assert rpy[0] == pytest.approx(math.pi / 2, abs=1e-6) and rpy[0] != math.pi / 2
    cfg = node_parameters("contact_node", shared)
    back = load_object({**{k: cfg[k] for k in ("shape", "radius", "length", "mass", "density")},
                        "position": CUP_POSITION, "orientation_rpy": rpy})
    assert rev2 == rev1 + 1 and id2 == back.digest() != id1
    assert (kv["object_revision"], kv["object_id"]) == (str(rev2), id2)

    # A 12-triangle box on /grasp/object, then the parameters again: back on the cup.
    run.mesh_pub.publish(_box_mesh())
    kv = run.verdict(lambda kv: kv["object"] == "grasp_object")
    rev3, id3 = _identity(listener, "contact_node")
    assert kv["object_revision"] == str(rev3) and kv["object_id"] == id3 != id0
    assert get_params(listener, "grasp_node", "object_mesh")["object_mesh"] == \
        get_params(listener, "contact_node", "object_mesh")["object_mesh"] != ""
    assert set_param(listener, "contact_node", "position", CUP_POSITION).successful
    kv = run.verdict(lambda kv: kv["object"] == cup.name and kv["reason_code"] == "ok")
    assert float(kv["cable_tension_N"]) == pytest.approx(ref.tension.total_N, rel=1e-3)
    rev4, id4 = _identity(listener, "contact_node")
    assert id4 == id2 and kv["object_revision"] == str(rev4) == str(rev3 + 1)
    for node in ("grasp_node", "rerun_node"):
        assert _identity(listener, node) == (rev4, id4), node

    # rerun_node's log names each object it recorded, as the verdicts do.
    rerun = run.procs[-1]
    deadline = time.monotonic() + 10
    while f"recording object revision {rev4}, id {id4}" not in rerun.log():
        assert time.monotonic() < deadline, rerun.log()[-3000:]
        time.sleep(0.1)
    logged = re.findall(r"recording object revision (\d+), id (\w+)", rerun.log())
    assert (str(rev1), id1) in logged and (str(rev3), id3) in logged


def _wait_identity(listener, node: str, predicate, timeout: float = 20.0) -> tuple[int, str]:
    deadline = time.monotonic() + timeout
    while not predicate(got := _identity(listener, node)):
        assert time.monotonic() < deadline, (node, got)
        time.sleep(0.1)
    return got


def test_a_follower_started_later_gets_the_current_object(start_node, listener, repo):
    """The object moved by /grasp/object_pose and then replaced by a mesh on /grasp/object
    before grasp_node starts: grasp_node starts on the owner's object (the mesh, at the moved
    pose, under the owner's revision and id), not on the shared start-up values (the cup)."""
    shared = repo / "config" / "handgrasp.yaml"
    contact = start_node("contact_node", params_file=shared)
    pose_pub = listener.publisher(topics.OBJECT_POSE, PoseStamped)
    mesh_pub = listener.publisher(topics.OBJECT_MESH, Mesh)
    listener.wait_for_subscribers(topics.OBJECT_POSE, topics.OBJECT_MESH)
    rev0, _ = _identity(listener, "contact_node")
    pose_pub.publish(_pose_msg())
    _wait_identity(listener, "contact_node", lambda got: got[0] == rev0 + 1)
    mesh_pub.publish(_box_mesh())
    rev2, id2 = _wait_identity(listener, "contact_node", lambda got: got[0] == rev0 + 2)

    cable = start_node("cable_node", "rate_hz:=20.0", params_file=shared)
    grasp = start_node("grasp_node", params_file=shared)
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    wrist = listener.publisher(topics.WRIST_ANGLE, Float64)
    listener.wait_for_subscribers(topics.WRIST_ANGLE)
    wrist.publish(Float64(data=1.0))
    verdicts = listener.wait_for(topics.VERDICT, lambda m: bool(m) and _values(m[-1])["object_revision"] == str(rev2),
                                 procs=[contact, cable, grasp], timeout=30)
    kv = _values(verdicts[-1])
    assert kv["object"] == "grasp_object" and kv["object_id"] == id2, kv
    assert _identity(listener, "grasp_node") == (rev2, id2)
    np.testing.assert_allclose(get_params(listener, "grasp_node", "position")["position"], MOVED[0], atol=1e-12)
    assert get_params(listener, "grasp_node", "object_mesh")["object_mesh"] == \
        get_params(listener, "contact_node", "object_mesh")["object_mesh"] != ""


def test_a_follower_that_cannot_get_the_owners_object_says_so(start_node, listener, repo):
    """grasp_node refuses meshes of more than 4 triangles, the owner takes the 12-triangle box:
    grasp_node cannot build the owner's object and answers every cloud with an ERROR verdict
    (object_not_synchronised, nothing analysed) instead of analysing the cup it had; once the
    owner's object is the cup again, it analyses again (ok, 32.0 N)."""
    shared = repo / "config" / "handgrasp.yaml"
    run = Wrist(start_node, listener, shared, grasp_args=("max_mesh_triangles:=4",))
    run.verdict(lambda kv: kv["reason_code"] == "ok")
    rev0, id0 = _identity(listener, "contact_node")
    run.mesh_pub.publish(_box_mesh())
    kv = run.verdict(lambda kv: kv["reason_code"] == "object_not_synchronised")
    rev1, id1 = _identity(listener, "contact_node")
    assert rev1 == rev0 + 1 and id1 != id0
    # the verdict names the object grasp_node last had (the cup), and analysed nothing
    assert (kv["object_revision"], kv["object_id"]) == (str(rev0), id0) and kv["cable_tension_N"] == "nan", kv
    latest = run.listener.get(topics.VERDICT)[-1].status[0]
    assert latest.level == latest.ERROR and "not received here" in latest.message, latest.message
    time.sleep(1.5)  # and stays so (the owner is read again every 1 s): the cup is never analysed again
    n = len(run.listener.get(topics.VERDICT))
    run.verdict(lambda kv: True)
    later = [_values(v) for v in run.listener.get(topics.VERDICT)[n:]]
    assert later and all(v["reason_code"] == "object_not_synchronised" for v in later), later
    grasp = run.procs[2]
    log = grasp.log()
    assert "mesh on /contact_node/object_mesh refused" in log and "not received here yet" in log, log[-3000:]

    assert set_param(listener, "contact_node", "position", CUP_POSITION).successful
    kv = run.verdict(lambda kv: kv["reason_code"] == "ok")
    assert float(kv["cable_tension_N"]) == pytest.approx(32.0, abs=0.05)
    rev2, id2 = _identity(listener, "contact_node")
    assert rev2 == rev1 + 1 and id2 == id0 and (kv["object_revision"], kv["object_id"]) == (str(rev2), id2)


def test_a_forged_parameter_event_is_not_followed(start_node, listener, kin, repo):
    """Reproducer 2 of issue 29: ParameterEvent{node: /contact_node, mass = 5.0} from a stranger.
    grasp_node and the planner ask the owner, which still says 0.2: nothing changes; a change
    the owner makes is followed (so the followers were listening)."""
    shared = repo / "config" / "handgrasp.yaml"
    run = Wrist(start_node, listener, shared,
                ("grasp_planner_node", "budget:=4", "top:=1", "robust_top:=0"))
    kv = run.verdict(lambda kv: kv["reason_code"] == "ok")
    rev0, id0 = _identity(listener, "contact_node")
    for node in ("grasp_node", "grasp_planner_node"):  # both have read the owner once
        deadline = time.monotonic() + 20
        while _identity(listener, node) != (rev0, id0):
            assert time.monotonic() < deadline, (node, _identity(listener, node))
            time.sleep(0.1)

    forged = ParameterEvent(node="/contact_node", changed_parameters=[Parameter("mass", value=5.0).to_parameter_msg()])
    pub = listener.create_publisher(ParameterEvent, "/parameter_events", qos_profile_parameter_events)
    deadline = time.monotonic() + 20
    while pub.get_subscription_count() < 2:  # grasp_node's and the planner's
        assert time.monotonic() < deadline, "the followers do not subscribe /parameter_events"
        time.sleep(0.05)
    time.sleep(0.5)
    for _ in range(5):
        forged.stamp = listener.node.get_clock().now().to_msg()
        pub.publish(forged)
        time.sleep(0.1)
    time.sleep(1.5)  # a follower would have mirrored it within ms (issue 29: it did)
    kv = run.verdict(lambda kv: True)
    assert kv["mass_kg"] == "0.2" and kv["reason_code"] == "ok", kv
    assert (kv["object_revision"], kv["object_id"]) == (str(rev0), id0)
    for node in ("grasp_node", "grasp_planner_node", "contact_node"):
        assert get_params(listener, node, "mass")["mass"] == 0.2, node
        assert _identity(listener, node) == (rev0, id0), node
    # The planner plans the owner's object and says which.
    listener.subscribe(topics.PLAN_VERDICTS, DiagnosticArray, latched=True)
    client = listener.create_client(Trigger, "/grasp_planner_node/plan")
    assert client.wait_for_service(timeout_sec=20)
    answer = call_until_answered(client, Trigger.Request(), 60)
    listener.destroy(client)
    assert f"object revision {rev0}, id {id0}" in answer.message, answer.message
    plan = listener.wait_for(topics.PLAN_VERDICTS, procs=run.procs)[-1]
    assert all((_values_of(st)["object_revision"], _values_of(st)["object_id"]) == (str(rev0), id0)
               for st in plan.status)

    # The owner's own change is followed (by GetParameters, not by the event's values).
    assert set_param(listener, "contact_node", "mass", 0.3).successful
    kv = run.verdict(lambda kv: kv["mass_kg"] == "0.3")
    rev1, id1 = _identity(listener, "contact_node")
    assert rev1 == rev0 + 1 and (kv["object_revision"], kv["object_id"]) == (str(rev1), id1)
    deadline = time.monotonic() + 20
    while get_params(listener, "grasp_planner_node", "mass")["mass"] != 0.3:
        assert time.monotonic() < deadline
        time.sleep(0.1)
    listener.destroy(pub)


def _values_of(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_a_contact_set_of_another_object_revision_is_not_analysed_with_this_one(start_node, listener, kin, repo):
    """Issue 29: a cloud naming an object revision before grasp_node's (one in flight when the
    object changed) is dropped and counted, never analysed with the new object; one naming a
    revision the owner has not reached is answered "not synchronised" after the wait; one naming
    the current revision is analysed (ok, 32.0 N). Clouds in the revision field's 32 bits."""
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import JointState, PointCloud2

    from handgrasp_ros.contacts import close_hand
    from handgrasp_ros.ros.contact_cloud import contacts_to_cloud
    from handgrasp_ros.ros.joint_state_msg import make_joint_state

    shared = repo / "config" / "handgrasp.yaml"
    contact = start_node("contact_node", params_file=shared)  # the owner; no joint state reaches it
    grasp = start_node("grasp_node", params_file=shared)
    rev, oid = _identity(listener, "contact_node")
    _wait_identity(listener, "grasp_node", lambda got: got == (rev, oid))
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    js_pub = listener.publisher(topics.GRASP_JOINT_STATES, JointState)
    cloud_pub = listener.publisher(topics.CONTACTS, PointCloud2)
    listener.wait_for_subscribers(topics.GRASP_JOINT_STATES, topics.CONTACTS)
    listener.wait_for_publishers(topics.VERDICT)
    cup, ref, settings = _cup_reference(kin, shared)
    closure = close_hand(kin, cup)
    angles, contacts = closure.joint_angles(1.0), closure.contacts_at(1.0)
    assert contacts

    def send(sec: int, revision: int) -> None:
        js_pub.publish(make_joint_state(kin.joint_names, angles, Time(sec=sec)))
        time.sleep(0.05)
        cloud_pub.publish(contacts_to_cloud(contacts, kin.link_names, Time(sec=sec), topics.PALM_FRAME, revision))

    def verdict_of(sec: int) -> dict[str, str]:
        got = listener.wait_for(topics.VERDICT, lambda m: any(v.header.stamp.sec == sec for v in m),
                                procs=[contact, grasp])
        return _values(next(v for v in got if v.header.stamp.sec == sec))

    send(11, rev - 1)  # an earlier object's contacts: no verdict
    send(12, rev)
    kv = verdict_of(12)
    assert kv["reason_code"] == "ok" and float(kv["cable_tension_N"]) == pytest.approx(32.0, abs=0.05), kv
    assert (kv["object_revision"], kv["object_id"]) == (str(rev), oid)
    send(13, rev + 1)  # a revision the owner does not have (yet)
    kv = verdict_of(13)
    assert kv["reason_code"] == "object_not_synchronised" and kv["cable_tension_N"] == "nan", kv
    assert f"computed for /contact_node's object revision {rev + 1}" in listener.get(topics.VERDICT)[-1].status[0].message
    send(14, rev + 2**32)  # the field holds the low 32 bits: this is the current revision
    assert verdict_of(14)["reason_code"] == "ok"
    assert not any(v.header.stamp.sec == 11 for v in listener.get(topics.VERDICT))
    log = grasp.log()
    assert log.count("dropped contacts of an earlier object: contact cloud computed for object revision "
                     f"{(rev - 1) & 0xFFFFFFFF}, this node has revision {rev}") == 1, log[-3000:]
    assert grasp.alive() and contact.alive()
