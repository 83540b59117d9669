"""cable_node built by colcon and run as its own process, as `ros2 run handgrasp_ros cable_node` would."""

from __future__ import annotations

import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from handgrasp_ros import topics
from handgrasp_ros.hand.cable import CableModel


@pytest.fixture
def cable(hand_config):
    return CableModel(hand_config)


def _latest_positions(listener, names):
    msg = listener.get(topics.JOINT_STATES)[-1]
    assert list(msg.name) == list(names)
    return np.array(msg.position)


def test_wrist_angle_drives_joint_states(start_node, listener, hand_config, cable, repo):
    node = start_node("cable_node", params_file=repo / "config" / "handgrasp.yaml")
    listener.subscribe(topics.JOINT_STATES, JointState)
    listener.subscribe(topics.FOLD, Float64)
    pub = listener.publisher(topics.WRIST_ANGLE, Float64)
    listener.wait_for(topics.JOINT_STATES, procs=[node])
    listener.wait_for_subscribers(topics.WRIST_ANGLE)
    angle = 0.6
    expected = cable.joint_angles(cable.fold_from_wrist_angle(angle).s)
    pub.publish(Float64(data=angle))
    listener.wait_for(topics.JOINT_STATES, lambda m: np.allclose(m[-1].position, expected, atol=1e-12), procs=[node])
    np.testing.assert_allclose(_latest_positions(listener, hand_config.joint_names), expected, atol=1e-12)
    s = cable.fold_from_wrist_angle(angle).s  # /hand/fold is its own topic: no order against the joint states
    listener.wait_for(topics.FOLD, lambda m: bool(m) and m[-1].data == pytest.approx(s), procs=[node])
    msg = listener.get(topics.JOINT_STATES)[-1]
    assert msg.header.stamp.sec > 0

    # Bad input: NaN and an unphysical angle are dropped, logged once, the last good state stays.
    for bad in (float("nan"), float("inf"), 25.0, float("nan")):
        pub.publish(Float64(data=bad))
    time.sleep(0.3)
    listener.clear(topics.JOINT_STATES)
    listener.wait_for(topics.JOINT_STATES, lambda m: len(m) >= 5, procs=[node])
    for m in listener.get(topics.JOINT_STATES):
        np.testing.assert_allclose(m.position, expected, atol=1e-12)
    log = node.log()
    assert log.count("dropped wrist angle") == 1 and "not finite" in log
    assert node.alive()

    # An excursion input works too.
    listener.publisher(topics.CABLE_EXCURSION, Float64)
    listener.wait_for_subscribers(topics.CABLE_EXCURSION)
    listener.publisher(topics.CABLE_EXCURSION, Float64).publish(Float64(data=0.01))
    exp2 = cable.joint_angles(0.01 / hand_config.full_fold_excursion)
    listener.wait_for(topics.JOINT_STATES, lambda m: np.allclose(m[-1].position, exp2, atol=1e-12), procs=[node])


def test_robot_description_reaches_a_late_subscriber(start_node, listener, repo):
    node = start_node("cable_node")
    listener.subscribe(topics.JOINT_STATES, JointState)
    listener.wait_for(topics.JOINT_STATES, procs=[node])
    time.sleep(0.5)  # the description was published long before we subscribe
    listener.subscribe(topics.ROBOT_DESCRIPTION, String, latched=True)
    msgs = listener.wait_for(topics.ROBOT_DESCRIPTION, procs=[node])
    assert msgs[-1].data == (repo / "urdf" / "raptor_hand.urdf").read_text()
    listener.unsubscribe(topics.ROBOT_DESCRIPTION)


def test_profile_and_rate(start_node, listener, cable):
    node = start_node("cable_node", "profile:=sine", "profile_period:=2.0", "rate_hz:=200.0")
    listener.subscribe(topics.JOINT_STATES, JointState)
    listener.subscribe(topics.FOLD, Float64)
    listener.wait_for(topics.FOLD, lambda m: len(m) > 0, procs=[node])
    listener.clear(topics.FOLD)
    listener.clear(topics.JOINT_STATES)
    time.sleep(1.0)
    folds = [m.data for m in listener.get(topics.FOLD)]
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in listener.get(topics.JOINT_STATES)])
    # 200 Hz by the node's own stamps (one per timer tick), not by how many arrived in a second
    # of the test's wall time: with the machine overloaded (load 11) only 139 of ~200 did
    assert len(stamps) >= 50 and len(folds) >= 50
    assert np.median(np.diff(stamps)) == pytest.approx(1 / 200.0, rel=0.2)
    assert max(folds) - min(folds) > 0.3  # the sine moves the hand
    assert all(0.0 <= s <= 1.0 for s in folds)
