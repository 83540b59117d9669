"""kinematics_node built by colcon and run as its own process, as `ros2 run handgrasp_ros kinematics_node` would."""

from __future__ import annotations

import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, PoseArray
from sensor_msgs.msg import JointState

from handgrasp_ros import topics
from handgrasp_ros.kinematics.fabrik import FabrikSolver


def _joint_state(names, positions, sec=0, nanosec=0):
    msg = JointState()
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.name = list(names)
    msg.position = [float(p) for p in positions]
    return msg


def _tips(msg: PoseArray) -> np.ndarray:
    return np.array([[p.position.x, p.position.y, p.position.z] for p in msg.poses])


@pytest.fixture
def kin_node(start_node, listener, repo):
    node = start_node("kinematics_node", params_file=repo / "config" / "handgrasp.yaml")
    listener.subscribe(topics.FINGERTIPS, PoseArray)
    listener.subscribe(topics.GRASP_FINGERTIPS, PoseArray)
    listener.subscribe(topics.IK_JOINT_STATES, JointState)
    listener.publisher(topics.JOINT_STATES, JointState)
    listener.publisher(topics.GRASP_JOINT_STATES, JointState)
    listener.wait_for_subscribers(topics.JOINT_STATES)
    listener.wait_for_subscribers(topics.GRASP_JOINT_STATES)
    listener.wait_for_publishers(topics.FINGERTIPS, topics.GRASP_FINGERTIPS, topics.IK_JOINT_STATES)
    return node


def test_joint_states_give_fingertips_equal_to_core_fk(kin_node, listener, kin, hand_config):
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    rng = np.random.default_rng(5)
    qs = [kin.angles_from_folds(float(s)) for s in rng.uniform(0, 1, 5)]
    for i, q in enumerate(qs):
        pub.publish(_joint_state(hand_config.joint_names, q, sec=100 + i, nanosec=7))
    msgs = listener.wait_for(topics.FINGERTIPS, lambda m: len(m) >= len(qs), procs=[kin_node])
    for i, (q, m) in enumerate(zip(qs, msgs)):
        assert m.header.frame_id == "palm"
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (100 + i, 7)
        assert len(m.poses) == 5
        np.testing.assert_allclose(_tips(m), kin.fingertip_positions(q), atol=1e-9)
        # orientation: the unit quaternion of the fingertip frame
        for p, T in zip(m.poses, kin.fingertip_poses(q)):
            x, y, z, w = p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w
            R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
            np.testing.assert_allclose(R, T[:3, :3], atol=1e-9)

    # a partial joint state updates the named joints and keeps the others
    listener.clear(topics.FINGERTIPS)
    idx = [hand_config.joint_names.index(j) for j in hand_config.finger("index").joint_names]
    q_partial = qs[-1].copy()
    q_partial[idx] = [0.1, 0.2, 0.3]
    pub.publish(_joint_state(hand_config.finger("index").joint_names, [0.1, 0.2, 0.3], sec=200))
    m = listener.wait_for(topics.FINGERTIPS, procs=[kin_node])[-1]
    np.testing.assert_allclose(_tips(m), kin.fingertip_positions(q_partial), atol=1e-9)


def test_free_and_stopped_hand_have_one_topic_each(kin_node, listener, kin, hand_config):
    """/hand/fingertips = FK of /hand/joint_states only, /grasp/fingertips = FK of /grasp/joint_states
    only, each with its input's stamp, in order, even when both carry the same stamps interleaved."""
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    gpub = listener.publisher(topics.GRASP_JOINT_STATES, JointState)
    n = 20
    free = [kin.angles_from_folds(0.9 * i / n) for i in range(n)]
    stopped = [kin.angles_from_folds(min(0.9 * i / n, 0.4)) for i in range(n)]  # "stopped" at s = 0.4
    for i in range(n):  # at 100 Hz: a burst beyond the subscription depth (10) would keep only the newest
        pub.publish(_joint_state(hand_config.joint_names, free[i], sec=500 + i))
        gpub.publish(_joint_state(hand_config.joint_names, stopped[i], sec=500 + i))
        time.sleep(0.01)
    hand = listener.wait_for(topics.FINGERTIPS, lambda m: len(m) >= n, procs=[kin_node])
    grasp = listener.wait_for(topics.GRASP_FINGERTIPS, lambda m: len(m) >= n, procs=[kin_node])
    time.sleep(0.3)
    hand, grasp = listener.get(topics.FINGERTIPS), listener.get(topics.GRASP_FINGERTIPS)
    assert [m.header.stamp.sec for m in hand] == list(range(500, 500 + n))  # one each, never backwards
    assert [m.header.stamp.sec for m in grasp] == list(range(500, 500 + n))
    for i in range(n):
        np.testing.assert_allclose(_tips(hand[i]), kin.fingertip_positions(free[i]), atol=1e-9)
        np.testing.assert_allclose(_tips(grasp[i]), kin.fingertip_positions(stopped[i]), atol=1e-9)
    # the two differ where the fingers were stopped (> 1 cm at the end): a topic mixing them would fail above
    assert np.linalg.norm(_tips(hand[-1]) - _tips(grasp[-1]), axis=1).max() > 0.01


def test_joint_states_outside_the_urdf_limits_are_dropped(kin_node, listener, kin, hand_config):
    """-1, 10 and 1e308 rad are refused (logged once with the joint and its limits, counted);
    a value within the 1e-6 rad round-off tolerance of a limit is accepted."""
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    gpub = listener.publisher(topics.GRASP_JOINT_STATES, JointState)
    i_mcp = hand_config.joint_names.index("index_mcp")
    lo, hi = hand_config.finger("index").joint_limits[0]
    q = kin.angles_from_folds(0.3)
    sec = 700
    for bad in (-1.0, 10.0, 1e308, hi + 1e-4, lo - 1e-4):
        b = q.copy()
        b[i_mcp] = bad
        pub.publish(_joint_state(hand_config.joint_names, b, sec=sec))
        gpub.publish(_joint_state(hand_config.joint_names, b, sec=sec))
        sec += 1
    pub.publish(_joint_state(["index_mcp"], [10.0], sec=sec))  # a partial one too
    edge = q.copy()
    edge[i_mcp] = hi + 5e-7  # round-off at the limit: accepted
    pub.publish(_joint_state(hand_config.joint_names, edge, sec=800))
    gpub.publish(_joint_state(hand_config.joint_names, edge, sec=800))
    hand = listener.wait_for(topics.FINGERTIPS, lambda m: any(x.header.stamp.sec == 800 for x in m), procs=[kin_node])
    grasp = listener.wait_for(topics.GRASP_FINGERTIPS, lambda m: any(x.header.stamp.sec == 800 for x in m), procs=[kin_node])
    time.sleep(0.2)
    assert [m.header.stamp.sec for m in listener.get(topics.FINGERTIPS)] == [800]
    assert [m.header.stamp.sec for m in listener.get(topics.GRASP_FINGERTIPS)] == [800]
    np.testing.assert_allclose(_tips(hand[-1]), kin.fingertip_positions(edge), atol=1e-9)
    np.testing.assert_allclose(_tips(grasp[-1]), kin.fingertip_positions(edge), atol=1e-9)
    log = kin_node.log()
    for t in (topics.JOINT_STATES, topics.GRASP_JOINT_STATES):
        assert log.count(f"dropped joint state on {t} (outside the joint limits)") == 1, log
    assert f"index_mcp = -1 rad not in [0, {hi:.6g}]" in log
    assert kin_node.alive()


def test_bad_joint_states_are_dropped(kin_node, listener, kin, hand_config):
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    q = kin.angles_from_folds(0.3)
    pub.publish(_joint_state(hand_config.joint_names, q, sec=1))
    listener.wait_for(topics.FINGERTIPS, procs=[kin_node])
    nan_q = q.copy()
    nan_q[3] = float("nan")
    pub.publish(_joint_state(hand_config.joint_names, nan_q, sec=2))
    pub.publish(_joint_state(hand_config.joint_names, nan_q, sec=3))
    pub.publish(_joint_state(["index_mcp", "wrist"], [0.1, 0.2], sec=4))
    pub.publish(_joint_state(hand_config.joint_names, q[:5], sec=5))
    three_velocities = _joint_state(hand_config.joint_names, q, sec=6)  # issue 29: it was taken
    three_velocities.velocity = [0.0, 0.0, 0.0]
    pub.publish(three_velocities)
    short_effort = _joint_state(hand_config.joint_names, q, sec=7)
    short_effort.effort = [0.0] * 13
    pub.publish(short_effort)
    full = _joint_state(hand_config.joint_names, q, sec=8)  # a good one after the bad ones
    full.velocity, full.effort = [0.0] * 14, [0.0] * 14
    pub.publish(full)
    msgs = listener.wait_for(topics.FINGERTIPS, lambda m: any(x.header.stamp.sec == 8 for x in m), procs=[kin_node])
    assert [m.header.stamp.sec for m in msgs] == [1, 8]
    np.testing.assert_allclose(_tips(msgs[-1]), kin.fingertip_positions(q), atol=1e-9)
    time.sleep(0.2)
    log = kin_node.log()
    assert log.count("dropped joint state on /hand/joint_states (non-finite)") == 1 and "non-finite positions" in log
    assert "unknown joint names ['wrist']" in log
    assert "(wrong array lengths): 14 joint names but 5 positions" in log
    assert kin_node.alive()


def test_ik_target_gives_a_joint_state_that_hits_it(kin_node, listener, hand_config):
    chain = FabrikSolver(hand_config).chain("middle")
    target = chain.tip_palm([0.5, 0.7, 0.4])
    pub = listener.publisher(topics.ik_target("middle"), PointStamped)
    listener.wait_for_subscribers(topics.ik_target("middle"))

    def send(p, frame="palm", sec=0):
        msg = PointStamped()
        msg.header.frame_id = frame
        msg.header.stamp = Time(sec=sec)
        msg.point.x, msg.point.y, msg.point.z = (float(v) for v in p)
        pub.publish(msg)

    send(target, sec=42)
    m = listener.wait_for(topics.IK_JOINT_STATES, procs=[kin_node])[-1]
    assert list(m.name) == list(hand_config.finger("middle").joint_names)
    assert m.header.stamp.sec == 42
    assert np.linalg.norm(np.asarray(chain.tip_palm(m.position)) - target) <= 1e-4
    assert all(lo <= a <= hi for a, (lo, hi) in zip(m.position, hand_config.finger("middle").joint_limits))

    # a target in another frame is rejected with a reason, and the node keeps running
    listener.clear(topics.IK_JOINT_STATES)
    send(target, frame="world")
    send([float("nan"), 0.0, 0.0])
    time.sleep(0.5)
    assert listener.get(topics.IK_JOINT_STATES) == []
    log = kin_node.log()
    assert "dropped middle IK target (frame): frame 'world' is not 'palm'" in log
    assert "not finite" in log
    assert kin_node.alive()
    # an unreachable target still answers, with the nearest configuration, and the log says so
    send(chain.to_palm(0.5, 0.0), frame="")
    m = listener.wait_for(topics.IK_JOINT_STATES, procs=[kin_node])[-1]
    assert np.allclose(m.position, [0.0, 0.0, 0.0], atol=1e-9)
    time.sleep(0.2)
    assert "UNREACHABLE" in kin_node.log() and "residual" in kin_node.log()
