"""grasp_node in its own process, fed by contact_node (also its own process) or by hand-made clouds."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Bool, Float64
from visualization_msgs.msg import MarkerArray

from handgrasp_ros import topics
from handgrasp_ros.evaluation import analyse_contacts
from handgrasp_ros.objects import load_object
from handgrasp_ros.resources import node_parameters
from handgrasp_ros.ros.contact_cloud import cloud_to_contacts
from handgrasp_ros.ros.joint_state_msg import make_joint_state
from handgrasp_ros.settings import GraspSettings

FINGERS = ("thumb", "index", "middle", "ring", "pinky")


@pytest.fixture(scope="module")
def grasp_params(repo):
    return node_parameters("grasp_node", repo / "config" / "handgrasp.yaml")


def _wrench(m: WrenchStamped) -> np.ndarray:
    f, t = m.wrench.force, m.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


def _values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


OUTPUTS = (topics.CONTACTS, topics.GRASP_JOINT_STATES, *(topics.finger_wrench(f) for f in FINGERS), topics.WRENCH_NET,
           topics.CABLE_TENSION, topics.FORCE_CLOSURE, topics.VERDICT, topics.MARKERS)


def _subscribe_outputs(listener):
    listener.subscribe(topics.CONTACTS, PointCloud2)
    listener.subscribe(topics.GRASP_JOINT_STATES, JointState)
    for f in FINGERS:
        listener.subscribe(topics.finger_wrench(f), WrenchStamped)
    listener.subscribe(topics.WRENCH_NET, WrenchStamped)
    listener.subscribe(topics.CABLE_TENSION, Float64)
    listener.subscribe(topics.FORCE_CLOSURE, Bool, latched=True)
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    listener.subscribe(topics.MARKERS, MarkerArray)


def _closed_hand_verdict(listener, kin, procs, grasp_params, timeout: float):
    """Close the hand (a full fold on /hand/joint_states, resent until grasp_node answers, as it
    may still be discovering contact_node) and return the last verdict with the contact cloud and
    stopped joint state of its stamp, and the shipped object they were analysed on."""
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    listener.wait_for_subscribers(topics.JOINT_STATES)
    stamp = listener.node.get_clock().now().to_msg()
    deadline = time.monotonic() + timeout
    while not listener.get(topics.VERDICT):
        pub.publish(make_joint_state(kin.joint_names, kin.angles_from_folds(1.0), stamp))
        time.sleep(0.2)
        assert time.monotonic() < deadline, "no verdict"
        for p in procs:
            assert p.alive(), p.log()
    verdict = listener.wait_for(topics.VERDICT, procs=procs)[-1]
    cloud = [c for c in listener.get(topics.CONTACTS) if c.header.stamp == verdict.header.stamp][-1]
    js = [j for j in listener.get(topics.GRASP_JOINT_STATES) if j.header.stamp == verdict.header.stamp][-1]
    obj = load_object({k: grasp_params[k] for k in ("shape", "radius", "length", "mass", "density", "position", "orientation_rpy")})
    return verdict, cloud, js, obj


#: The pipeline test's cone facets (not the default 8: the markers must draw the configured pyramid).
FACETS = 6


def test_pipeline_verdict_matches_the_core(start_node, listener, kin, repo, grasp_params):
    contact = start_node("contact_node", params_file=repo / "config" / "handgrasp.yaml")
    grasp = start_node("grasp_node", f"cone_facets:={FACETS}", params_file=repo / "config" / "handgrasp.yaml")
    procs = [contact, grasp]
    _subscribe_outputs(listener)
    # Every output matched before the first input: a verdict's companions (tension, wrenches) are
    # published once per input, and this loop stops at the first verdict (the tension's reader
    # matched after it once, under load, and got nothing).
    listener.wait_for_publishers(*OUTPUTS)
    verdict, cloud, js, obj = _closed_hand_verdict(listener, kin, procs, grasp_params, timeout=20)

    # The core on the same (float32) contacts and stopped joint state.
    contacts = cloud_to_contacts(cloud, kin.link_names)
    settings = GraspSettings(gravity_direction=tuple(grasp_params["gravity_direction"]), mu=grasp_params["mu"])
    core = analyse_contacts(kin, obj, contacts, np.array(js.position), replace(settings, cone_facets=FACETS))

    st = verdict.status[0]
    v = _values(st)
    assert st.level == {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}[core.level]
    assert st.message == core.reason and st.message
    assert core.holds and v["holds"] == "true"  # the shipped default object holds within the limit
    assert v["holds"] == ("true" if core.holds else "false")
    assert (v["cone_decided"], v["solver"]) == (core.cone_decided, core.solver)  # which cone and solver decided
    assert v["force_closure"] == ("true" if core.force_closure else "false")
    assert int(v["contacts"]) == len(core.contacts) == len(contacts) > 0
    assert float(v["cable_tension_N"]) == pytest.approx(core.tension.total_N, rel=1e-6)
    tension = listener.wait_for(topics.CABLE_TENSION, lambda m: len(m) > 0, procs=procs)[-1].data
    assert tension == pytest.approx(core.tension.total_N, rel=1e-6)
    closure = listener.wait_for(topics.FORCE_CLOSURE, lambda m: len(m) > 0, procs=procs)[-1].data
    assert closure == core.force_closure

    # Finger wrenches sum to the net, and the net balances gravity (m g along gravity_direction).
    def at_stamp(topic):
        return [m for m in listener.wait_for(topic, lambda ms: any(x.header.stamp == verdict.header.stamp for x in ms),
                                             procs=procs) if m.header.stamp == verdict.header.stamp][-1]

    total = sum(_wrench(at_stamp(topics.finger_wrench(f))) for f in FINGERS)
    net = _wrench(at_stamp(topics.WRENCH_NET))
    np.testing.assert_allclose(total, net, atol=1e-9)
    g = np.asarray(grasp_params["gravity_direction"]) * obj.mass * 9.80665
    np.testing.assert_allclose(net[:3], -g, atol=1e-5)
    assert at_stamp(topics.WRENCH_NET).header.frame_id == "palm"
    markers = listener.wait_for(topics.MARKERS, procs=procs)[-1]
    assert sum(1 for m in markers.markers if m.ns == "forces") == len(contacts)
    # each contact's cone: the FACETS edges of the analysed pyramid, apex to end (2 points each)
    cones = [m for m in markers.markers if m.ns == "cones"][0]
    assert len(cones.points) == 2 * FACETS * len(contacts)


def test_malformed_clouds_are_dropped(start_node, listener, repo):
    grasp = start_node("grasp_node", params_file=repo / "config" / "handgrasp.yaml")
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    pub = listener.publisher(topics.CONTACTS, PointCloud2)
    listener.wait_for_subscribers(topics.CONTACTS)
    listener.wait_for_publishers(topics.VERDICT)
    bad = PointCloud2()
    bad.header.frame_id = "palm"
    bad.width, bad.height, bad.point_step = 3, 1, 40
    bad.data = bytes(17)  # truncated
    wrong_frame = PointCloud2()
    wrong_frame.header.frame_id = "world"
    # Published until the node has logged both reasons (the first ones may precede the DDS match).
    deadline = time.monotonic() + 30
    while not ("malformed point cloud" in grasp.log() and "is not 'palm'" in grasp.log()):
        assert time.monotonic() < deadline, grasp.log()
        pub.publish(bad)
        pub.publish(wrong_frame)
        time.sleep(0.2)
    assert grasp.alive()
    assert not listener.get(topics.VERDICT)  # nothing was analysed from them
    # An empty but well-formed cloud is a real input: the verdict says there is no contact.
    from handgrasp_ros.ros.contact_cloud import contacts_to_cloud

    pub.publish(contacts_to_cloud([], ["palm"], None, "palm"))
    v = listener.wait_for(topics.VERDICT, procs=[grasp])[-1]
    assert v.status[0].level == DiagnosticStatus.ERROR and "contact" in v.status[0].message.lower()
    log = grasp.log()
    assert "malformed point cloud" in log and "is not 'palm'" in log


def test_joint_states_outside_the_urdf_limits_are_not_used(start_node, listener, kin, hand_config, repo, grasp_params):
    """A stopped joint state with angles outside the limits is refused: the cloud of its stamp is
    analysed with the next good joint state (as the core computes it), not with the bad angles."""
    from builtin_interfaces.msg import Time

    from handgrasp_ros.contacts import close_hand
    from handgrasp_ros.ros.contact_cloud import contacts_to_cloud

    grasp = start_node("grasp_node", params_file=repo / "config" / "handgrasp.yaml")
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    js_pub = listener.publisher(topics.GRASP_JOINT_STATES, JointState)
    cloud_pub = listener.publisher(topics.CONTACTS, PointCloud2)
    listener.wait_for_subscribers(topics.GRASP_JOINT_STATES)
    listener.wait_for_subscribers(topics.CONTACTS)
    listener.wait_for_publishers(topics.VERDICT)
    obj = load_object({k: grasp_params[k] for k in ("shape", "radius", "length", "mass", "density", "position", "orientation_rpy")})
    closure = close_hand(kin, obj)
    good = closure.joint_angles(1.0)
    contacts = closure.contacts_at(1.0)
    cloud = contacts_to_cloud(contacts, kin.link_names, Time(sec=5), "palm")
    touching = sorted({c.finger for c in contacts if c.finger != "palm"})
    bad = good.copy()
    for f in touching:
        bad[kin.cable.finger_slice(f)] = [lo - 1.0 for lo, _ in hand_config.finger(f).joint_limits]
    js_pub.publish(make_joint_state(kin.joint_names, good, Time(sec=4)))
    time.sleep(0.2)
    js_pub.publish(make_joint_state(kin.joint_names, bad, Time(sec=5)))  # refused
    time.sleep(0.2)
    cloud_pub.publish(cloud)  # waits for a joint state of its stamp or later
    time.sleep(0.3)
    js_pub.publish(make_joint_state(kin.joint_names, good, Time(sec=6)))
    v = listener.wait_for(topics.VERDICT, lambda m: any(x.header.stamp.sec == 5 for x in m), procs=[grasp])[-1]
    settings = GraspSettings(gravity_direction=tuple(grasp_params["gravity_direction"]), mu=grasp_params["mu"])
    got = _values(v.status[0])
    ref = analyse_contacts(kin, obj, cloud_to_contacts(cloud, kin.link_names), good, settings)
    with_bad = analyse_contacts(kin, obj, cloud_to_contacts(cloud, kin.link_names), bad, settings)
    assert float(got["cable_tension_N"]) == pytest.approx(ref.tension.total_N, rel=1e-6)
    # the bad angles would have given another tension: the check above tells them apart
    assert with_bad.tension is None or not with_bad.tension.feasible or \
        abs(with_bad.tension.total_N - ref.tension.total_N) > 1e-3 * abs(ref.tension.total_N)
    log = grasp.log()
    assert log.count("dropped joint state (outside the joint limits)") == 1, log
    assert grasp.alive()


def test_with_stability_produced_the_verdict_is_the_produced_forces(start_node, listener, kin, repo, grasp_params):
    """The shipped cup holds by the weak verdict (32 N); the forces the hand produces through its
    whippletree let it slip at every pull, over DDS as in the core."""
    contact = start_node("contact_node", params_file=repo / "config" / "handgrasp.yaml")
    grasp = start_node("grasp_node", "stability:=produced", params_file=repo / "config" / "handgrasp.yaml")
    procs = [contact, grasp]
    listener.subscribe(topics.CONTACTS, PointCloud2)
    listener.subscribe(topics.GRASP_JOINT_STATES, JointState)
    listener.subscribe(topics.VERDICT, DiagnosticArray)
    listener.subscribe(topics.CABLE_TENSION, Float64)
    listener.wait_for_publishers(topics.VERDICT, topics.CONTACTS, topics.CABLE_TENSION)
    verdict, cloud, js, obj = _closed_hand_verdict(listener, kin, procs, grasp_params, timeout=30)
    settings = GraspSettings(gravity_direction=tuple(grasp_params["gravity_direction"]), mu=grasp_params["mu"],
                             stability="produced")
    core = analyse_contacts(kin, obj, cloud_to_contacts(cloud, kin.link_names), np.array(js.position), settings)
    st = verdict.status[0]
    v = _values(st)
    assert v["stability"] == "produced" and v["transmission"] == "whippletree"
    assert v["reason_code"] == core.reason_code.value == "slips_at_every_pull" and v["holds"] == "false"
    assert v["weak_reason_code"] == "ok" and st.message == core.reason and st.level == DiagnosticStatus.ERROR
    assert v["cable_tension_N"] == "nan" and v["least_pull_N"] == "nan"
    tension = listener.wait_for(topics.CABLE_TENSION, lambda m: len(m) > 0, procs=procs)[-1].data
    assert tension != tension  # NaN: it cannot hold
