"""Fuzz over DDS (issue 18): every input topic of the suite gets a seeded random mix of valid and
malformed messages (wrong field types and sizes, non-finite values, huge arrays) for a few
seconds; afterwards every node is alive and the pipeline's answer to a wrist angle equals the
one before the fuzzing.

Nodes: cable_node -> contact_node -> grasp_node, kinematics_node, rerun_node (recording to a
file), from the package's config files. Valid object poses are part of the mix and the home
pose is sent again at the end; valid meshes are not (a mesh replaces the configured cylinder,
so the answer afterwards could not equal the one before), malformed ones are.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Point, PointStamped, Pose, PoseArray, PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState, PointCloud2, PointField
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Float64

from handgrasp_ros import topics
from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.resources import node_parameters
from handgrasp_ros.ros.contact_cloud import array_to_cloud, cloud_to_array, contacts_to_array
from handgrasp_ros.ros.joint_state_msg import make_joint_state

SEED = 20251216
FUZZ_PER_TOPIC = 60  # hostile messages per input topic (15 topics)
NODES = ("cable_node", "contact_node", "grasp_node", "kinematics_node")
HOME = tuple(node_parameters("contact_node")["position"])  # the default object of config/handgrasp.yaml
Q_HOME = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # w x y z: rpy (pi/2, 0, 0)
BAD_FLOATS = (float("nan"), float("inf"), -float("inf"), 1e308, -1e308)


class Fuzzer:
    """Random valid / malformed messages per topic, from one seeded generator."""

    def __init__(self, kin, rng: np.random.Generator) -> None:
        self.kin, self.rng = kin, rng
        # The huge messages are built once (building them is slow in Python) and sent again.
        self.huge_js = make_joint_state([f"j{i}" for i in range(100_000)], np.zeros(100_000), Time())
        self.huge_mesh = Mesh()
        self.huge_mesh.vertices = [Point(x=0.01 * (i % 7), y=0.01 * (i % 5), z=0.0) for i in range(40_000)]
        self.huge_mesh.triangles = [MeshTriangle(vertex_indices=[0, 1, 2])] * 30_000  # over max_mesh_triangles
        self.huge_tips = PoseArray()
        self.huge_tips.header.frame_id = topics.PALM_FRAME
        self.huge_tips.poses = [Pose() for _ in range(10_000)]

    def bad_float(self) -> float:
        return float(self.rng.choice(BAD_FLOATS))

    def stamp(self, listener):
        return listener.node.get_clock().now().to_msg()

    def scalar(self, lo: float, hi: float) -> Float64:
        if self.rng.random() < 0.5:
            return Float64(data=float(self.rng.uniform(lo, hi)))
        return Float64(data=self.bad_float() if self.rng.random() < 0.7 else float(self.rng.uniform(-1e6, 1e6)))

    def joint_state(self, stamp) -> JointState:
        names, r = list(self.kin.joint_names), self.rng.random()
        q = self.kin.angles_from_folds(float(self.rng.uniform(0, 1)))
        if r < 0.4:
            return make_joint_state(names, q, stamp)
        m = make_joint_state(names, q, stamp)
        kind = self.rng.integers(6)
        if kind == 0:
            m.position[int(self.rng.integers(len(names)))] = self.bad_float()
        elif kind == 1:
            m.position = list(m.position)[:-3]
        elif kind == 2:
            m.name = [f"joint_{i}" for i in range(len(names))]
        elif kind == 3:
            m = self.huge_js
        elif kind == 4:
            m.name = names[:1] * len(names)
        else:
            m.position = []
        return m

    def cloud(self, stamp) -> PointCloud2:
        n = int(self.rng.integers(1, 6))
        cs = [Contact(point=self.rng.uniform(-0.1, 0.1, 3), normal=np.array([0.0, 0.0, 1.0]), finger="index",
                      link="index_distal") for _ in range(n)]
        a = contacts_to_array(cs, self.kin.link_names)
        msg = array_to_cloud(a, stamp)
        kind = self.rng.integers(8)
        if kind == 0:
            return msg
        if kind == 1:
            msg.fields[int(self.rng.integers(len(msg.fields)))].datatype = int(self.rng.choice([0, 9, 99, 255]))
        elif kind == 2:
            msg.width = int(self.rng.choice([65, 100_000, 2**31 - 1]))
        elif kind == 3:
            msg.data = bytes(self.rng.integers(0, 256, int(self.rng.integers(0, 400)), dtype=np.uint8))
        elif kind == 4:
            b = cloud_to_array(msg).copy()
            field = str(self.rng.choice(["finger", "link", "depth", "x", "normal_y"]))
            b[0][field] = {"finger": 99, "link": 999, "depth": 1e30}.get(field, float("nan"))
            msg = array_to_cloud(b, stamp)
        elif kind == 5:
            msg.point_step = int(self.rng.choice([0, 1, 39, 10_000]))
        elif kind == 6:
            msg.fields = [PointField(name="x", offset=0, datatype=7, count=int(self.rng.integers(2, 1000)))]
        else:
            msg.header.frame_id = "world"
        return msg

    def pose(self, stamp) -> PoseStamped:
        m = PoseStamped()
        m.header.stamp, m.header.frame_id = stamp, topics.PALM_FRAME
        p, o = m.pose.position, m.pose.orientation
        p.x, p.y, p.z = (float(x) for x in self.rng.uniform(-0.3, 0.3, 3))
        q = self.rng.normal(size=4)
        o.w, o.x, o.y, o.z = (float(x) for x in q / np.linalg.norm(q))
        kind = self.rng.integers(5)
        if kind == 1:
            p.x = self.bad_float()
        elif kind == 2:
            o.w = o.x = o.y = o.z = 0.0
        elif kind == 3:
            m.header.frame_id = "base_link"
        elif kind == 4:
            p.y = 5.0
        return m

    def mesh(self) -> Mesh:
        m = Mesh()
        kind = self.rng.integers(4)
        if kind == 0:
            return m
        m.vertices = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in self.rng.uniform(-0.05, 0.05, (4, 3))]
        m.triangles = [MeshTriangle(vertex_indices=[0, 1, 2]), MeshTriangle(vertex_indices=[0, 2, 3])]
        if kind == 1:
            m.vertices[1].x = self.bad_float()
        elif kind == 2:
            m.triangles[0].vertex_indices = [0, 1, int(self.rng.integers(4, 2**31 - 1))]
        else:
            m = self.huge_mesh
        return m

    def target(self, stamp) -> PointStamped:
        m = PointStamped()
        m.header.stamp, m.header.frame_id = stamp, topics.PALM_FRAME
        m.point.x, m.point.y, m.point.z = (float(x) for x in self.rng.uniform(-0.15, 0.15, 3))
        if self.rng.random() < 0.5:
            m.point.y = self.bad_float()
        return m

    def wrench(self, stamp) -> WrenchStamped:
        m = WrenchStamped()
        m.header.stamp, m.header.frame_id = stamp, topics.PALM_FRAME
        m.wrench.force.x = float(self.rng.uniform(-5, 5)) if self.rng.random() < 0.5 else self.bad_float()
        return m

    def verdict(self, stamp) -> DiagnosticArray:
        m = DiagnosticArray()
        m.header.stamp = stamp
        if self.rng.random() < 0.5:
            m.status = [DiagnosticStatus(level=DiagnosticStatus.WARN, name="fuzz", message="x" * int(self.rng.integers(0, 5000)))]
        return m

    def fingertips(self, stamp) -> PoseArray:
        m = PoseArray()
        m.header.stamp, m.header.frame_id = stamp, topics.PALM_FRAME
        n = int(self.rng.choice([0, 5, 5, 10_000]))
        if n == 10_000:
            return self.huge_tips
        m.poses = [Pose() for _ in range(n)]
        if n and self.rng.random() < 0.5:
            m.poses[0].position.x = self.bad_float()
        return m


def _answer(listener, kin, pub_wrist, procs, fold: float = 1.0, timeout: float = 30.0):
    """(verdict, fingertips) for a wrist angle commanding ``fold``, matched through the stamp of
    cable_node's joint state with that fold's angles."""
    q = kin.cable.joint_angles(fold)
    deadline = time.monotonic() + timeout
    # cleared once: the answer is to a wrist angle sent from here on; not at every resend, which
    # threw away a joint state whose verdict was still on its way when the first answers of a
    # loaded start-up took longer than a resend period (no verdict in 30 s on a fresh clone)
    listener.clear(topics.JOINT_STATES)
    while True:
        pub_wrist.publish(Float64(data=float(kin.cable.wrist_angle_for_fold(fold))))
        end = min(deadline, time.monotonic() + 3.0)
        while time.monotonic() < end:
            for js in listener.get(topics.JOINT_STATES):
                # the test's own fuzzed joint states (any length) may still arrive, late under load
                if len(js.position) == len(q) and np.allclose(js.position, q, atol=1e-9):
                    v = [m for m in listener.get(topics.VERDICT) if m.header.stamp == js.header.stamp]
                    t = [m for m in listener.get(topics.FINGERTIPS) if m.header.stamp == js.header.stamp]
                    if v and t:
                        return v[0], t[0], js
            for p in procs:
                assert p.alive(), f"{p.name} exited with {p.proc.returncode}:\n{p.log()[-3000:]}"
            time.sleep(0.05)
        assert time.monotonic() < deadline, "no verdict for the wrist angle"


def _values(v) -> dict[str, str]:
    return {kv.key: kv.value for kv in v.status[0].values if kv.key != "solve_time_ms"}


def _assert_same_values(a: dict[str, str], b: dict[str, str]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        try:
            assert float(a[k]) == pytest.approx(float(b[k]), rel=1e-6, abs=1e-6, nan_ok=True), k
        except ValueError:
            assert a[k] == b[k], k


def test_fuzz_every_input_topic(start_node, listener, kin, repo, tmp_path):
    shared = repo / "config" / "handgrasp.yaml"
    procs = [start_node(n, params_file=shared) for n in NODES]
    procs.append(start_node("rerun_node", f"save:={tmp_path / 'fuzz.rrd'}", params_file=shared))  # follows contact_node's object
    for t, ty in ((topics.JOINT_STATES, JointState), (topics.VERDICT, DiagnosticArray), (topics.FINGERTIPS, PoseArray)):
        listener.subscribe(t, ty)
    wrist = listener.publisher(topics.WRIST_ANGLE, Float64)
    listener.wait_for_subscribers(topics.WRIST_ANGLE)
    listener.wait_for_publishers(topics.VERDICT, topics.FINGERTIPS)
    v0, tips0, _ = _answer(listener, kin, wrist, procs, timeout=60.0)  # six processes starting on a loaded machine

    fz = Fuzzer(kin, np.random.default_rng(SEED))
    gen = {
        topics.WRIST_ANGLE: (Float64, lambda s: fz.scalar(-1.0, 2.0)),
        topics.CABLE_EXCURSION: (Float64, lambda s: fz.scalar(0.0, 0.03)),
        topics.JOINT_STATES: (JointState, fz.joint_state),
        topics.GRASP_JOINT_STATES: (JointState, fz.joint_state),
        topics.CONTACTS: (PointCloud2, fz.cloud),
        topics.OBJECT_POSE: (PoseStamped, fz.pose),
        topics.OBJECT_MESH: (Mesh, lambda s: fz.mesh()),
        topics.FOLD: (Float64, lambda s: fz.scalar(0.0, 1.0)),
        topics.CABLE_TENSION: (Float64, lambda s: fz.scalar(0.0, 100.0)),
        topics.WRENCH_NET: (WrenchStamped, fz.wrench),
        topics.finger_wrench("index"): (WrenchStamped, fz.wrench),
        topics.VERDICT: (DiagnosticArray, fz.verdict),
        topics.FINGERTIPS: (PoseArray, fz.fingertips),
        **{topics.ik_target(f): (PointStamped, fz.target) for f in ("index", "thumb")},
    }
    pubs = {t: listener.publisher(t, ty) for t, (ty, _) in gen.items()}
    listener.wait_for_subscribers(*pubs)  # one settle for all of them
    # A fixed schedule (each topic FUZZ_PER_TOPIC times, in a random order), not a time budget:
    # on a loaded machine a timed loop sent some topics only 3 messages.
    names = sorted(gen)
    schedule = [t for t in names for _ in range(FUZZ_PER_TOPIC)]
    fz.rng.shuffle(schedule)
    sent = dict.fromkeys(names, 0)
    for t in schedule:
        pubs[t].publish(gen[t][1](fz.stamp(listener)))
        sent[t] += 1
        time.sleep(0.002)
    assert set(sent.values()) == {FUZZ_PER_TOPIC}, sent
    for p in procs:
        assert p.alive(), f"{p.name} exited with {p.proc.returncode}:\n{p.log()[-3000:]}"

    # The home pose again (valid poses moved the object), then the same wrist angle as before.
    home = PoseStamped()
    home.header.frame_id = topics.PALM_FRAME
    home.pose.position.x, home.pose.position.y, home.pose.position.z = HOME
    o = home.pose.orientation
    o.w, o.x, o.y, o.z = Q_HOME
    time.sleep(1.0)
    deadline = time.monotonic() + 20.0  # a fuzzed pose may still be in flight under load: home again
    while True:
        pubs[topics.OBJECT_POSE].publish(home)
        time.sleep(1.0)
        v1, tips1, js = _answer(listener, kin, wrist, procs)
        if v1.status[0].message == v0.status[0].message or time.monotonic() > deadline:
            break
    assert v1.status[0].message == v0.status[0].message, "\n".join(p.log()[-1500:] for p in procs[1:3])
    # The object's identity changed: every fuzzed pose and mesh the owner took counted its revision
    # up, and the home pose is the cup again to round-off (a new id); the analysis is the same.
    after, before = _values(v1), _values(v0)
    assert int(after["object_revision"]) > int(before["object_revision"]), (after, before)
    identity = ("object_revision", "object_id")
    _assert_same_values({k: x for k, x in after.items() if k not in identity},
                        {k: x for k, x in before.items() if k not in identity})
    got = np.array([[p.position.x, p.position.y, p.position.z] for p in tips1.poses])
    np.testing.assert_allclose(got, kin.fingertip_positions(np.array(js.position)), atol=1e-9)
    np.testing.assert_allclose(got, [[p.position.x, p.position.y, p.position.z] for p in tips0.poses], atol=1e-9)
    for p in procs:
        assert p.stop(timeout=30) == 0, f"{p.name}:\n{p.log()[-3000:]}"
        assert "Traceback" not in p.log(), f"{p.name}:\n{p.log()[-3000:]}"
