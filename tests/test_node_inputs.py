"""Input bounds and output checks of the nodes (issue 18, issue 20 item 6), without ROS processes."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import Point, PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState, PointField
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Float64

from handgrasp_ros import topics
from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.exceptions import GraspInputError, ObjectError
from handgrasp_ros.point_cloud import revisions_ahead
from handgrasp_ros.ros.contact_cloud import (
    CONTACT_CORE_DTYPE,
    CONTACT_DTYPE,
    array_to_cloud,
    cloud_to_contacts,
    contacts_to_array,
    read_contact_cloud,
)
from handgrasp_ros.ros.input_limits import MAX_CONTACTS
from handgrasp_ros.ros.object_msgs import mesh_arrays, object_pose_from_msg
from handgrasp_ros.ros.output_check import non_finite_fields, refuse_reason


def _array(kin, n: int = 2, revision: int | None = None) -> np.ndarray:
    cs = [Contact(point=np.array([0.1, 0.01 * i, -0.03]), normal=np.array([0.0, 0.0, 1.0]), finger="index",
                  link="index_distal") for i in range(n)]
    return contacts_to_array(cs, kin.link_names, revision)


def test_a_cloud_names_the_object_revision_of_its_contacts(kin):
    """Issue 29: contact_node's clouds name the object revision (low 32 bits, every point); a
    cloud without the field, or without points, names none."""
    msg = array_to_cloud(_array(kin, 3, revision=7))
    assert msg.point_step == 44 and [f.name for f in msg.fields][-1] == "object_revision"
    got = read_contact_cloud(msg, kin.link_names)
    assert got.object_revision == 7 and len(got.contacts) == 3
    assert read_contact_cloud(array_to_cloud(_array(kin, 3, revision=2**40 + 5)), kin.link_names).object_revision == 5
    core = array_to_cloud(_array(kin, 3))
    assert core.point_step == 40 and _array(kin).dtype == CONTACT_CORE_DTYPE
    assert read_contact_cloud(core, kin.link_names).object_revision is None
    assert read_contact_cloud(array_to_cloud(_array(kin, 0, revision=7)), kin.link_names).object_revision is None
    a = _array(kin, 3, revision=7)
    a[2]["object_revision"] = 8
    with pytest.raises(GraspInputError, match="point 2: object_revision differs from point 0's 7"):
        cloud_to_contacts(array_to_cloud(a), kin.link_names)
    msg = array_to_cloud(_array(kin, 3, revision=7))
    msg.fields[-1] = PointField(name="object_revision", offset=40, datatype=PointField.FLOAT32, count=1)
    with pytest.raises(GraspInputError, match="'object_revision' must be an integer type"):
        cloud_to_contacts(msg, kin.link_names)


@pytest.mark.parametrize("wire,revision,ahead", [
    (5, 5, 0), (6, 5, 1), (4, 5, -1), (0, -1, 1), (0, 2**32 - 1, 1), (2**32 - 1, 0, -1), (3, 2**33 + 1, 2),
])
def test_revisions_are_compared_modulo_the_field(wire, revision, ahead):
    assert revisions_ahead(wire, revision) == ahead


def test_valid_cloud_round_trips(kin):
    got = cloud_to_contacts(array_to_cloud(_array(kin)), kin.link_names)
    assert [c.link for c in got] == ["index_distal", "index_distal"]
    np.testing.assert_allclose(got[1].point, [0.1, 0.01, -0.03], atol=1e-7)


def test_unknown_datatype_is_refused(kin):
    msg = array_to_cloud(_array(kin))
    msg.fields[6] = PointField(name="finger", offset=24, datatype=99, count=1)
    with pytest.raises(GraspInputError, match="finger.*unknown PointField datatype 99"):
        cloud_to_contacts(msg, kin.link_names)


def test_wrong_datatype_kind_is_refused(kin):
    msg = array_to_cloud(_array(kin))
    msg.fields[0] = PointField(name="x", offset=0, datatype=PointField.INT32, count=1)
    with pytest.raises(GraspInputError, match="'x' must be a float type"):
        cloud_to_contacts(msg, kin.link_names)


def test_oversized_cloud_is_refused_before_reading(kin):
    msg = array_to_cloud(_array(kin, MAX_CONTACTS))
    assert len(cloud_to_contacts(msg, kin.link_names)) == MAX_CONTACTS
    big = array_to_cloud(_array(kin, 1))
    big.width = 100_000  # data is one point long: the bound must fire before the length check
    with pytest.raises(GraspInputError, match=f"100000 points: more than the {MAX_CONTACTS}"):
        cloud_to_contacts(big, kin.link_names)


def test_short_data_is_refused(kin):
    msg = array_to_cloud(_array(kin, 3))
    msg.width = 4
    with pytest.raises(GraspInputError, match="need 160"):
        cloud_to_contacts(msg, kin.link_names)


@pytest.mark.parametrize("field,value,match", [
    ("finger", 99, "finger 99 not in -1..4"),
    ("finger", -2, "finger -2 not in -1..4"),
    ("link", 999, "link 999 not a URDF link index"),
    ("link", -1, "link -1 not a URDF link index"),
    ("depth", 1e30, "depth not finite or outside"),
    ("depth", np.nan, "depth not finite or outside"),
    ("depth", -0.01, "depth not finite or outside"),
    ("x", np.nan, "point not finite"),
    ("x", 1e30, "point farther than 1.0 m"),
    ("normal_z", 0.0, "normal is not a unit vector"),
])
def test_point_out_of_range_is_refused(kin, field, value, match):
    a = _array(kin, 3)
    a[1][field] = value
    with pytest.raises(GraspInputError, match="point 1: " + match):
        cloud_to_contacts(array_to_cloud(a), kin.link_names)


def test_missing_field_is_refused(kin):
    msg = array_to_cloud(_array(kin))
    msg.fields = [f for f in msg.fields if f.name != "depth"]
    with pytest.raises(GraspInputError, match="no field 'depth'"):
        cloud_to_contacts(msg, kin.link_names)


def _pose(x: float) -> PoseStamped:
    m = PoseStamped()
    m.header.frame_id = topics.PALM_FRAME
    m.pose.position.x = x
    m.pose.orientation.w = 1.0
    return m


def test_pose_outside_workspace_is_refused():
    assert object_pose_from_msg(_pose(0.99))[0, 3] == pytest.approx(0.99)
    for x in (1.01, 1e308):
        with pytest.raises(ObjectError, match="farther than 1.0 m"):
            object_pose_from_msg(_pose(x))


def _mesh(n_tri: int, scale: float = 0.01) -> Mesh:
    m = Mesh()
    m.vertices = [Point(x=scale * i, y=scale * (i % 2), z=0.0) for i in range(n_tri + 2)]
    m.triangles = [MeshTriangle(vertex_indices=[i, i + 1, i + 2]) for i in range(n_tri)]
    return m


def test_mesh_bound():
    v, t = mesh_arrays(_mesh(10), max_triangles=10)
    assert v.shape == (12, 3) and t.shape == (10, 3)
    with pytest.raises(ObjectError, match="11 triangles: more than max_mesh_triangles = 10"):
        mesh_arrays(_mesh(11), max_triangles=10)
    with pytest.raises(ObjectError, match="larger than 10.0 m"):
        mesh_arrays(_mesh(3, scale=1e30))


def test_non_finite_outputs_are_named(kin):
    w = WrenchStamped()
    assert non_finite_fields(w) == []
    w.wrench.torque.y = float("inf")
    assert non_finite_fields(w) == ["wrench.torque.y"]
    assert "wrench.torque.y" in refuse_reason(topics.WRENCH_NET, w)
    js = JointState(name=["a", "b"], position=[0.0, float("nan")])
    assert non_finite_fields(js) == ["position"]
    a = _array(kin)
    assert refuse_reason(topics.CONTACTS, array_to_cloud(a)) is None
    a[0]["y"] = np.nan
    assert non_finite_fields(array_to_cloud(a)) == ["data[y]"]
    # The one documented exception: /grasp/cable_tension NaN = cannot hold.
    assert refuse_reason(topics.CABLE_TENSION, Float64(data=float("nan"))) is None
    assert refuse_reason(topics.FOLD, Float64(data=float("nan"))) is not None
    assert CONTACT_DTYPE.itemsize == 44 and CONTACT_CORE_DTYPE.itemsize == 40


def test_object_mesh_logged_once_per_geometry(kin):
    from handgrasp_ros.objects import load_object
    from handgrasp_ros.viz.rerun_log import GraspRecorder

    rec = GraspRecorder(kinematics=kin, memory=True)
    obj = load_object({"shape": "cylinder", "radius": 0.03, "length": 0.1, "position": [0.08, 0.0, -0.05]})
    rec.log_object(0.0, obj)
    size1 = len(rec.memory_bytes())
    T = obj.pose.copy()
    for k in range(50):  # a stream of pose changes: transforms only
        T[0, 3] = 0.08 + 1e-4 * k
        rec.log_object(0.01 * (k + 1), obj.with_pose(T))
    size2 = len(rec.memory_bytes())
    assert rec.objects_logged == 1
    mesh_bytes = len(obj.display_mesh.vertices) * 24
    assert size2 < 0.5 * 50 * mesh_bytes, (size1, size2)
    rec.log_object(1.0, load_object({"shape": "sphere", "radius": 0.03, "position": [0.08, 0.0, -0.05]}))
    assert rec.objects_logged == 2
    rec.close()


@pytest.mark.parametrize("field, values, words", [
    ("velocity", [0.0, 0.0, 0.0], "3 velocities"),
    ("effort", [0.0] * 13, "13 efforts"),
    ("position", [0.0] * 13, "13 positions"),
])
def test_joint_state_arrays_of_the_wrong_length_are_refused(kin, field, values, words):
    """Issue 29: 14 names and positions but 3 velocities was taken; velocity and effort are
    empty or one value per name, position one value per name."""
    from handgrasp_ros.ros.joint_state_msg import JointLimits, JointStateReader, JointStateRejected

    reader = JointStateReader(kin, JointLimits(kin.config))
    good = JointState(name=list(kin.joint_names), position=[0.0] * len(kin.joint_names))
    np.testing.assert_array_equal(reader.angles(good), np.zeros(len(kin.joint_names)))
    full = JointState(name=list(kin.joint_names), position=[0.0] * 14, velocity=[0.0] * 14, effort=[0.0] * 14)
    assert reader.angles(full).shape == (14,)
    bad = JointState(name=list(kin.joint_names), position=[0.0] * 14)
    setattr(bad, field, values)
    with pytest.raises(JointStateRejected, match=f"14 joint names but {words}") as e:
        reader.angles(bad)
    assert e.value.kind == "wrong array lengths"


def test_joint_state_reader_kinds(kin):
    from handgrasp_ros.ros.joint_state_msg import JointLimits, JointStateReader, JointStateRejected

    reader = JointStateReader(kin, JointLimits(kin.config))
    partial = JointStateReader(kin, JointLimits(kin.config), partial=True)
    names = list(kin.joint_names)
    lo = kin.config.fingers[0].joint_limits[0][0]
    cases = [(JointState(name=[], position=[]), "empty"),
             (JointState(name=names[:2] + names[:1], position=[0.0] * 3), "repeated joint names"),
             (JointState(name=["nope"], position=[0.0]), "unknown joint names"),
             (JointState(name=names, position=[float("nan")] + [0.0] * 13), "non-finite"),
             (JointState(name=names[:3], position=[0.0] * 3), "missing joints"),
             (JointState(name=names, position=[lo - 0.1] + [0.0] * 13), "outside the joint limits")]
    for msg, kind in cases:
        with pytest.raises(JointStateRejected) as e:
            reader.angles(msg)
        assert e.value.kind == kind, (msg, str(e.value))
    assert partial.angles(JointState(name=names[:3], position=[0.1, 0.0, 0.0]))[0] == pytest.approx(0.1)


def test_a_pose_only_change_moves_the_object_it_does_not_load_it(repo):
    """A stream of /grasp/object_pose messages moves the loaded object (its meshes shared, not
    loaded again) and gives the digest a full load of the same values gives, so a follower
    that loads in full agrees with the owner; any other change loads."""
    from handgrasp_ros.nodes.object_input import _spec_object
    from handgrasp_ros.nodes.object_params import OBJECT_PARAMETERS
    from handgrasp_ros.resources import node_parameters

    cfg = node_parameters("contact_node", repo / "config" / "handgrasp.yaml")
    values = {k: cfg[k] for k in OBJECT_PARAMETERS}
    cup = _spec_object(values)
    moved_values = {**values, "position": [0.065, 0.0, -0.052], "orientation_rpy": [1.0, 0.2, -0.3]}
    moved = _spec_object(moved_values, (values, cup))
    loaded = _spec_object(moved_values)
    assert moved.collision_parts[0].vertices is cup.collision_parts[0].vertices  # moved, not loaded
    assert loaded.collision_parts[0].vertices is not cup.collision_parts[0].vertices
    np.testing.assert_array_equal(moved.pose, loaded.pose)
    assert moved.digest() == loaded.digest() != cup.digest()
    heavier = _spec_object({**moved_values, "mass": 0.5}, (values, cup))
    assert heavier.mass == 0.5 and heavier.collision_parts[0].vertices is not cup.collision_parts[0].vertices
