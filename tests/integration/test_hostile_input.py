"""Hostile input over DDS against the node executables (issue 18 items 1-6, issue 20 item 6).

Each test: the pipeline (contact_node -> grasp_node, the package's config files) answers a
good joint state; the hostile message goes out; then the same good joint state with a new
stamp: every node is alive and its verdict and net wrench equal those of the run before.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Point, PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState, PointCloud2, PointField
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Float64

from handgrasp_ros import topics
from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp.verdict import ReasonCode
from handgrasp_ros.resources import node_parameters
from handgrasp_ros.ros.contact_cloud import CONTACT_DTYPE, array_to_cloud, cloud_to_array, contacts_to_array
from handgrasp_ros.ros.joint_state_msg import make_joint_state
from handgrasp_ros.ros.output_check import non_finite_fields

FINGERS = ("thumb", "index", "middle", "ring", "pinky")
#: The default object's pose in config/handgrasp.yaml: position, and rpy (pi/2, 0, 0) as a quaternion.
HOME = tuple(node_parameters("contact_node")["position"])
Q_HOME = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # w x y z


def _values(verdict) -> dict[str, str]:
    """The verdict's key-values but its timing and the object's identity (a pose restored from a
    quaternion is the same object to round-off, under a new revision and digest)."""
    return {kv.key: kv.value for kv in verdict.status[0].values
            if kv.key not in ("solve_time_ms", "object_revision", "object_id")}


def _wrench(m: WrenchStamped) -> np.ndarray:
    f, t = m.wrench.force, m.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


class Pipeline:
    """contact_node + grasp_node and the test's publishers; :meth:`answer` = one good input."""

    def __init__(self, start_node, listener, kin, repo, extra: tuple[str, ...] = ()) -> None:
        self.listener, self.kin = listener, kin
        self.sent = 0  # joint states answer() published
        self.procs = [start_node("contact_node", *extra, params_file=repo / "config" / "handgrasp.yaml"),
                      start_node("grasp_node", *extra, params_file=repo / "config" / "handgrasp.yaml")]
        for t, ty in ((topics.VERDICT, DiagnosticArray), (topics.WRENCH_NET, WrenchStamped),
                      (topics.CONTACTS, PointCloud2), (topics.CABLE_TENSION, Float64),
                      (topics.GRASP_JOINT_STATES, JointState)):
            listener.subscribe(t, ty)
        for f in FINGERS:
            listener.subscribe(topics.finger_wrench(f), WrenchStamped)
        self.pub = {t: listener.publisher(t, ty) for t, ty in (
            (topics.JOINT_STATES, JointState), (topics.CONTACTS, PointCloud2),
            (topics.OBJECT_MESH, Mesh), (topics.OBJECT_POSE, PoseStamped))}
        listener.wait_for_subscribers(*self.pub)  # one settle for all of them
        # every output the tests read, matched before the first input (each is published once per input)
        listener.wait_for_publishers(topics.VERDICT, topics.WRENCH_NET, topics.CONTACTS, topics.CABLE_TENSION,
                                     topics.GRASP_JOINT_STATES, *(topics.finger_wrench(f) for f in FINGERS))

    def alive(self) -> None:
        for p in self.procs:
            assert p.alive(), f"{p.name} exited with {p.proc.returncode}:\n{p.log()[-3000:]}"

    def answer(self, fold: float = 1.0, timeout: float = 30.0):
        """(verdict, net wrench or None, stamp) for one joint state at ``fold``; retried until
        the nodes have discovered each other."""
        deadline = time.monotonic() + timeout
        while True:
            stamp = self.listener.node.get_clock().now().to_msg()
            self.pub[topics.JOINT_STATES].publish(make_joint_state(self.kin.joint_names, self.kin.angles_from_folds(fold), stamp))
            self.sent += 1
            end = min(deadline, time.monotonic() + 3.0)
            while time.monotonic() < end:
                got = [v for v in self.listener.get(topics.VERDICT) if v.header.stamp == stamp]
                if got:
                    return got[0], self._net_wrench(got[0], stamp, deadline), stamp
                self.alive()
                time.sleep(0.02)
            assert time.monotonic() < deadline, "no verdict for a good joint state"

    def _net_wrench(self, verdict, stamp, deadline: float):
        """The net wrench of ``stamp``. Every verdict but an overlap comes with one, published on
        another topic, so it may arrive later (under load, seconds later): waited for; after an
        overlap verdict, None unless one shows up within 0.2 s."""
        def net():
            return next((w for w in self.listener.get(topics.WRENCH_NET) if w.header.stamp == stamp), None)

        if _values(verdict).get("reason_code") == ReasonCode.OBJECT_OVERLAPS_HAND.value:
            time.sleep(0.2)
            return net()
        while (w := net()) is None:
            assert time.monotonic() < deadline, "a verdict without its net wrench"
            self.alive()
            time.sleep(0.02)
        return w

    def same_as(self, before, fold: float = 1.0) -> None:
        """The node is alive and a good input's outputs equal ``before`` (from :meth:`answer`)."""
        self.alive()
        v, net, _ = self.answer(fold)
        v0, net0, _ = before
        assert v.status[0].message == v0.status[0].message
        assert v.status[0].level == v0.status[0].level
        a, b = _values(v), _values(v0)
        assert a.keys() == b.keys()
        for k in a:  # numbers to round-off (a pose restored from a quaternion), text exactly
            try:
                assert float(a[k]) == pytest.approx(float(b[k]), rel=1e-6, abs=1e-6, nan_ok=True), k
            except ValueError:
                assert a[k] == b[k], k
        assert (net is None) == (net0 is None)
        if net is not None:
            np.testing.assert_allclose(_wrench(net), _wrench(net0), rtol=1e-6, atol=1e-9)

    def pose(self, position, q=Q_HOME) -> None:
        m = PoseStamped()
        m.header.frame_id = topics.PALM_FRAME
        m.header.stamp = self.listener.node.get_clock().now().to_msg()
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(x) for x in position)
        o = m.pose.orientation
        o.w, o.x, o.y, o.z = q
        self.pub[topics.OBJECT_POSE].publish(m)

    def log_has(self, name: str, text: str, timeout: float = 10.0) -> None:
        p = next(p for p in self.procs if p.name == name)
        deadline = time.monotonic() + timeout
        while text not in p.log():
            assert time.monotonic() < deadline, f"{name} did not log {text!r}:\n{p.log()[-3000:]}"
            time.sleep(0.05)

    def no_non_finite_outputs(self) -> None:
        for t in [topics.WRENCH_NET, topics.CONTACTS, topics.GRASP_JOINT_STATES] + [topics.finger_wrench(f) for f in FINGERS]:
            for m in self.listener.get(t):
                assert non_finite_fields(m) == [], (t, non_finite_fields(m))


@pytest.fixture
def pipe(start_node, listener, kin, repo):
    return Pipeline(start_node, listener, kin, repo)


def _cloud(kin, n: int = 3) -> PointCloud2:
    cs = [Contact(point=np.array([0.1, 0.001 * i, -0.03]), normal=np.array([0.0, 0.0, 1.0]), finger="index",
                  link="index_distal") for i in range(n)]
    return array_to_cloud(contacts_to_array(cs, kin.link_names), frame_id="palm")


def test_unknown_cloud_datatype_does_not_kill_grasp_node(pipe, kin):
    before = pipe.answer()
    msg = _cloud(kin)
    msg.fields[6] = PointField(name="finger", offset=24, datatype=99, count=1)
    pipe.pub[topics.CONTACTS].publish(msg)
    pipe.log_has("grasp_node", "unknown PointField datatype 99")
    pipe.same_as(before)


def test_huge_contact_cloud_is_refused(pipe, kin):
    before = pipe.answer()
    a = np.zeros(100_000, dtype=CONTACT_DTYPE)
    a["normal_z"] = 1.0
    a["link"] = 1
    pipe.pub[topics.CONTACTS].publish(array_to_cloud(a))
    pipe.log_has("grasp_node", "100000 points: more than the 64")
    pipe.same_as(before)


@pytest.mark.parametrize("field,value,reason", [
    ("finger", 99, "finger 99 not in -1..4"),
    ("link", 999, "link 999 not a URDF link index"),
    ("depth", 1e30, "depth not finite or outside [0, 0.5] m"),
])
def test_cloud_values_outside_the_model_are_refused(pipe, kin, field, value, reason):
    before = pipe.answer()
    a = cloud_to_array(_cloud(kin)).copy()
    a[0][field] = value
    pipe.pub[topics.CONTACTS].publish(array_to_cloud(a))
    pipe.log_has("grasp_node", reason)
    pipe.same_as(before)


def _cylinder_mesh(sections: int) -> Mesh:
    """A closed cylinder (r 0.03 m, 0.1 m long) of 4 x ``sections`` triangles."""
    import trimesh

    tm = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=sections)
    m = Mesh()
    m.vertices = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in tm.vertices]
    m.triangles = [MeshTriangle(vertex_indices=[int(i) for i in f]) for f in tm.faces]
    return m


def test_large_mesh_is_refused_and_the_old_object_serves(pipe, kin):
    before = pipe.answer()
    big = _cylinder_mesh(50_000)  # 200,000 triangles
    t0 = time.monotonic()
    pipe.pub[topics.OBJECT_MESH].publish(big)
    pipe.log_has("contact_node", "200000 triangles: more than max_mesh_triangles = 20000", timeout=30)
    pipe.same_as(before)
    assert time.monotonic() - t0 < 30.0


def test_pose_outside_the_workspace_is_refused(pipe):
    before = pipe.answer()
    pipe.pose((1e308, 0.0, 0.0))
    pipe.log_has("contact_node", "farther than 1.0 m from the palm")
    pipe.same_as(before)
    pipe.no_non_finite_outputs()


def test_object_overlapping_the_open_hand_gets_a_verdict_and_no_wrench(pipe, listener):
    before = pipe.answer()
    pipe.pose((0.0, 0.0, 0.0))  # the object's centre at the palm origin
    deadline = time.monotonic() + 20
    while True:
        v, net, stamp = pipe.answer()
        if _values(v).get("reason_code") == ReasonCode.OBJECT_OVERLAPS_HAND.value:
            break
        assert time.monotonic() < deadline, v.status[0].message
    assert v.status[0].level == DiagnosticStatus.ERROR and "overlaps the open hand" in v.status[0].message
    assert _values(v)["holds"] == "false" and float(_values(v)["overlap_depth_m"]) > 1e-3
    assert net is None
    assert not [w for f in FINGERS for w in listener.get(topics.finger_wrench(f)) if w.header.stamp == stamp]
    tension = listener.get(topics.CABLE_TENSION)[-1]
    assert math.isnan(tension.data)  # the documented "cannot hold"
    pipe.no_non_finite_outputs()
    pipe.pose(HOME)
    pipe.same_as(before)


def test_a_burst_is_skipped_not_queued(start_node, listener, kin, repo):
    """3,000 joint states at once: the stages take the newest, count what they skipped, and a
    good input right after gets its verdict without the whole burst worked off before it."""
    pipe = Pipeline(start_node, listener, kin, repo)
    before = pipe.answer()
    pub = pipe.pub[topics.JOINT_STATES]
    base = listener.node.get_clock().now().nanoseconds
    folds = np.linspace(0.3, 1.0, 3000)
    msgs = []
    for i, s in enumerate(folds):
        ns = base + 1000 * (i + 1)
        stamp = type(before[2])(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        msgs.append(make_joint_state(kin.joint_names, kin.angles_from_folds(float(s)), stamp))
    for m in msgs:
        pub.publish(m)
    t0 = time.monotonic()
    pipe.same_as(before)
    lag = time.monotonic() - t0
    verdicts = {(v.header.stamp.sec, v.header.stamp.nanosec) for v in listener.get(topics.VERDICT)}
    burst = sum((m.header.stamp.sec, m.header.stamp.nanosec) in verdicts for m in msgs)
    for p in pipe.procs:
        assert p.stop(timeout=30) == 0, p.log()[-2000:]
    import re

    contact_log = pipe.procs[0].log()
    m = re.search(r"processed (\d+) joint states.*skipped stale joint states (\d+)", contact_log)
    assert m, contact_log[-2000:]
    processed, skipped = int(m.group(1)), int(m.group(2))
    # Not every message of the burst was worked off: the subscription drops some before the
    # callback sees them when it overflows (DDS does not count those for us), the stage skips what
    # waited longer than 0.5 s (counted in `skipped`). Besides the burst, contact_node got the good
    # inputs of answer() (resent every 3 s until answered: more than two under load).
    assert processed < 3000 and processed + skipped <= 3000 + pipe.sent, (processed, skipped, pipe.sent)
    assert burst < 3000, burst
    # No wall-clock bound: how long working off 0.5 s of stale inputs takes depends on the load
    # (6.2 s at a load of 24 on 2 cores); a backlog is shown by the counts above, a hang by this.
    assert lag < 60.0, (lag, burst)


def test_rerun_recording_does_not_grow_by_a_mesh_per_pose(start_node, listener, kin, tmp_path):
    pytest.importorskip("datafusion")
    from handgrasp_ros.viz import read_rrd, rows

    rrd = tmp_path / "poses.rrd"
    # its own object (no contact_node here to follow): the topics reach only an object's owner
    node = start_node("rerun_node", f"save:={rrd}", "object_source:=''", "shape:=cylinder", "radius:=0.03",
                      "length:=0.1", "position:=[0.065, 0.0, -0.052]", "log_rate_hz:=1000.0")
    pub = listener.publisher(topics.OBJECT_POSE, PoseStamped)
    mesh_pub = listener.publisher(topics.OBJECT_MESH, Mesh)
    listener.wait_for_subscribers(topics.OBJECT_POSE)
    listener.wait_for_subscribers(topics.OBJECT_MESH)
    for k in range(100):  # object poses are a state (depth 1): paced so that most are taken
        m = PoseStamped()
        m.header.frame_id = topics.PALM_FRAME
        m.pose.position.x = 0.065 + 1e-4 * k
        m.pose.orientation.w = 1.0
        pub.publish(m)
        time.sleep(0.02)
    mesh_pub.publish(_cylinder_mesh(50_000))  # refused by the bound: not recorded
    deadline = time.monotonic() + 30
    while "200000 triangles" not in node.log():
        assert time.monotonic() < deadline and node.alive(), node.log()[-2000:]
        time.sleep(0.1)
    assert node.stop(timeout=30) == 0, node.log()[-3000:]
    assert "200000 triangles" in node.log()
    assert "object meshes logged 1;" in node.log(), node.log()[-2000:]
    df = read_rrd(rrd)
    verts = rows(df, "object", "Mesh3D", "vertex_positions")[0][1]
    poses = rows(df, "object", "Transform3D", "translation")
    assert len(poses) >= 20
    mesh_bytes = verts.size * 4 * 3  # positions, normals and about as much in indices
    assert rrd.stat().st_size < 0.25 * len(poses) * mesh_bytes + 200_000, (rrd.stat().st_size, len(poses), mesh_bytes)
