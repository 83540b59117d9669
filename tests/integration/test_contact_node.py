"""contact_node built by colcon and run as its own process."""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import Point
from sensor_msgs.msg import JointState, PointCloud2
from shape_msgs.msg import Mesh, MeshTriangle

from handgrasp_ros import topics
from handgrasp_ros.contacts import close_hand
from handgrasp_ros.objects import load_object
from handgrasp_ros.resources import node_parameters
from handgrasp_ros.ros.contact_cloud import cloud_to_array, cloud_to_contacts
from handgrasp_ros.ros.joint_state_msg import make_joint_state


def _cup(repo):
    params = node_parameters("contact_node", repo / "config" / "handgrasp.yaml")
    keys = ("shape", "radius", "length", "mass", "density", "position", "orientation_rpy")
    return load_object({k: params[k] for k in keys})


def test_contacts_and_stopped_joint_states(start_node, listener, kin, repo):
    node = start_node("contact_node", params_file=repo / "config" / "handgrasp.yaml")
    listener.subscribe(topics.GRASP_JOINT_STATES, JointState)
    listener.subscribe(topics.CONTACTS, PointCloud2)
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    listener.wait_for_subscribers(topics.JOINT_STATES)
    listener.wait_for_publishers(topics.GRASP_JOINT_STATES, topics.CONTACTS)
    closure = close_hand(kin, _cup(repo))
    s = 0.8
    stamp = listener.node.get_clock().now().to_msg()
    pub.publish(make_joint_state(kin.joint_names, kin.angles_from_folds(s), stamp))
    js = listener.wait_for(topics.GRASP_JOINT_STATES, procs=[node])[-1]
    np.testing.assert_allclose(js.position, closure.joint_angles(s), atol=1e-9)
    assert list(js.name) == list(kin.joint_names)
    cloud = listener.wait_for(topics.CONTACTS, procs=[node])[-1]
    assert cloud.header.frame_id == "palm" and cloud.header.stamp == stamp
    got = cloud_to_contacts(cloud, kin.link_names)
    want = closure.contacts_at(s)
    assert len(got) == len(want) >= 2
    for g, w in zip(got, want):
        assert (g.finger, g.link, g.face) == (w.finger, w.link, w.face)
        np.testing.assert_allclose(g.point, w.point, atol=1e-6)
        np.testing.assert_allclose(g.normal, w.normal, atol=1e-6)
    assert set(cloud_to_array(cloud).dtype.names) >= {"x", "normal_z", "finger", "link", "face", "depth"}

    # bad input: an empty mesh, a mesh with a bad index, a NaN joint state: dropped, node keeps going
    bad_mesh = listener.publisher(topics.OBJECT_MESH, Mesh)
    listener.wait_for_subscribers(topics.OBJECT_MESH)
    bad_mesh.publish(Mesh())
    m = Mesh()
    m.vertices = [Point(x=0.0, y=0.0, z=0.0), Point(x=1.0, y=0.0, z=0.0), Point(x=0.0, y=1.0, z=0.0)]
    m.triangles = [MeshTriangle(vertex_indices=[0, 1, 7])]
    bad_mesh.publish(m)
    nan = kin.angles_from_folds(s)
    nan[3] = float("nan")
    pub.publish(make_joint_state(kin.joint_names, nan, stamp))
    time.sleep(0.5)
    listener.clear(topics.GRASP_JOINT_STATES)
    pub.publish(make_joint_state(kin.joint_names, kin.angles_from_folds(0.1), stamp))
    js = listener.wait_for(topics.GRASP_JOINT_STATES, procs=[node])[-1]
    np.testing.assert_allclose(js.position, closure.joint_angles(0.1), atol=1e-9)
    log = node.log()
    assert log.count("dropped object mesh") == 1 and "dropped joint state" in log
    assert node.alive()


def test_joint_states_outside_the_urdf_limits_are_dropped(start_node, listener, kin, hand_config, repo):
    """-1, 10 and 1e308 rad, and 3 velocities for 14 joints: no stopped joint state, no contacts, one
    log line per kind; round-off at a limit passes."""
    node = start_node("contact_node", params_file=repo / "config" / "handgrasp.yaml")
    listener.subscribe(topics.GRASP_JOINT_STATES, JointState)
    listener.subscribe(topics.CONTACTS, PointCloud2)
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    listener.wait_for_subscribers(topics.JOINT_STATES)
    listener.wait_for_publishers(topics.GRASP_JOINT_STATES, topics.CONTACTS)
    from builtin_interfaces.msg import Time

    i_mcp = hand_config.joint_names.index("middle_mcp")
    hi = hand_config.finger("middle").joint_limits[0][1]
    q = kin.angles_from_folds(0.5)
    for k, bad in enumerate((-1.0, 10.0, 1e308)):
        b = q.copy()
        b[i_mcp] = bad
        pub.publish(make_joint_state(kin.joint_names, b, Time(sec=10 + k)))
    three_velocities = make_joint_state(kin.joint_names, q, Time(sec=15))  # issue 29: it was taken
    three_velocities.velocity = [0.0, 0.0, 0.0]
    pub.publish(three_velocities)
    edge = kin.angles_from_folds(0.5)
    edge[i_mcp] = hi + 5e-7
    pub.publish(make_joint_state(kin.joint_names, edge, Time(sec=20)))
    listener.wait_for(topics.GRASP_JOINT_STATES, lambda m: any(x.header.stamp.sec == 20 for x in m), procs=[node])
    listener.wait_for(topics.CONTACTS, lambda m: any(x.header.stamp.sec == 20 for x in m), procs=[node])
    time.sleep(0.2)
    assert [m.header.stamp.sec for m in listener.get(topics.GRASP_JOINT_STATES)] == [20]
    assert [m.header.stamp.sec for m in listener.get(topics.CONTACTS)] == [20]
    log = node.log()
    assert log.count("dropped joint state (outside the joint limits)") == 1, log
    assert f"middle_mcp = -1 rad not in [0, {hi:.6g}]" in log
    assert log.count("dropped joint state (wrong array lengths): 14 joint names but 3 velocities") == 1, log
    assert node.alive()


def test_a_tendon_hand_wraps_the_object_over_dds(start_node, listener, kin, repo, tmp_path):
    """finger_model: tendon (issue 27): contact_node publishes the wrapped angles on
    /grasp/joint_states (the index curls round a rod its proximal link touches: the core's
    closing read at that fold) and the links touching by then on /grasp/contacts; grasp_node
    judges them with the tendon's per-joint statics."""
    import math

    import yaml
    from diagnostic_msgs.msg import DiagnosticArray

    from handgrasp_ros.contacts.wrapping import wrap_finger
    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics import HandKinematics
    from handgrasp_ros.resources import default_hand_config
    from tests.integration.test_parameters import get_params
    from tests.test_tendon import _rod_against_the_proximal_link

    data = yaml.safe_load(default_hand_config().read_text())
    data["finger_model"] = "tendon"
    hand = tmp_path / "tendon_hand.yaml"
    hand.write_text(yaml.safe_dump(data))
    tk = HandKinematics(load_hand_config(hand))
    rod, centre = _rod_against_the_proximal_link(kin, 0.02)
    shared = yaml.safe_load((repo / "config" / "handgrasp.yaml").read_text())
    shared["/**"]["ros__parameters"].update(
        hand_config=str(hand), shape="cylinder", radius=0.02, length=0.014, mass=0.05,
        position=[float(v) for v in centre], orientation_rpy=[math.pi / 2, 0.0, 0.0], stability="produced")
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump(shared))
    contact = start_node("contact_node", params_file=params)
    grasp = start_node("grasp_node", params_file=params)
    listener.subscribe(topics.GRASP_JOINT_STATES, JointState)
    listener.subscribe(topics.CONTACTS, PointCloud2)
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    listener.wait_for_subscribers(topics.JOINT_STATES)
    listener.wait_for_publishers(topics.GRASP_JOINT_STATES, topics.CONTACTS, topics.VERDICT)
    # grasp_node has found contact_node (it read the owner's object): their endpoints have matched
    identity = ("object_revision", "object_id")
    deadline = time.monotonic() + 30
    while get_params(listener, "grasp_node", *identity) != get_params(listener, "contact_node", *identity):
        assert time.monotonic() < deadline and grasp.alive(), grasp.log()[-2000:]
        time.sleep(0.05)
    time.sleep(0.5)
    cfg = tk.config.finger("index")
    full = wrap_finger(tk, rod, "index")
    s = 0.9
    stamp = listener.node.get_clock().now().to_msg()
    pub.publish(make_joint_state(tk.joint_names, tk.angles_from_folds(s), stamp))
    js = listener.wait_for(topics.GRASP_JOINT_STATES, procs=[contact])[-1]
    index = np.array(js.position)[tk.cable.finger_slice("index")]
    np.testing.assert_allclose(index, full.angles_at(s * cfg.cable_excursion, cfg.tendon), atol=1e-9)
    coupled = close_hand(kin, rod).joint_angles(s)[kin.cable.finger_slice("index")]
    assert abs(index[0] - coupled[0]) < 1e-4  # stopped where it touched
    assert index[1] > coupled[1] + 0.1  # ... and curled beyond it, where the coupled finger stops whole
    cloud = listener.wait_for(topics.CONTACTS, procs=[contact])[-1]
    links = {c.link for c in cloud_to_contacts(cloud, tk.link_names)}
    assert {"index_proximal", "index_distal"} <= links
    v = listener.wait_for(topics.VERDICT, lambda m: any(x.header.stamp == stamp for x in m), procs=[grasp])[-1]
    kv = {x.key: x.value for x in v.status[0].values}
    assert kv["stability"] == "produced" and int(kv["contacts"]) == cloud.width
    assert contact.alive() and grasp.alive()
