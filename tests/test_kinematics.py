"""Jacobians of HandKinematics against central finite differences (1e-6 relative).

FK against Hwang 2025's planar equations is tested in tests/test_fk_planar.py.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

H = 1e-6  # rad, central-difference step
REL = 1e-6


def _random_angles(rng, hand_config):
    return np.concatenate([rng.uniform([l for l, _ in f.joint_limits], [h for _, h in f.joint_limits])
                           for f in hand_config.fingers])


def _close(J, J_fd):
    scale = max(np.abs(J_fd).max(), 1e-12)
    assert np.abs(J - J_fd).max() <= REL * scale, np.abs(J - J_fd).max() / scale


def test_tip_jacobian_matches_finite_differences(kin, hand_config):
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = _random_angles(rng, hand_config)
        for k, f in enumerate(hand_config.fingers):
            J = kin.tip_jacobian(f.name, q)
            assert J.shape == (3, kin.n_joints)
            J_fd = np.zeros_like(J)
            for j in range(kin.n_joints):
                dq = np.zeros(kin.n_joints)
                dq[j] = H
                J_fd[:, j] = (kin.fingertip_positions(q + dq)[k] - kin.fingertip_positions(q - dq)[k]) / (2 * H)
            _close(J, J_fd)
            # only the finger's own columns move its tip
            sl = kin.cable.finger_slice(f.name)
            others = np.delete(J, np.arange(kin.n_joints)[sl], axis=1)
            assert np.abs(others).max() == 0.0


def _point_at(kin, q, link, p_local):
    T = kin.link_poses(q)[link]
    return T[:3, :3] @ p_local + T[:3, 3]


def test_point_jacobian_matches_finite_differences(kin, hand_config):
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = _random_angles(rng, hand_config)
        for f in hand_config.fingers:
            for link in f.link_names:
                p_local = rng.uniform(-0.01, 0.02, 3)
                p = _point_at(kin, q, link, p_local)  # palm frame at q
                J = kin.point_jacobian(link, p, q)
                J_fd = np.zeros_like(J)
                for j in range(kin.n_joints):
                    dq = np.zeros(kin.n_joints)
                    dq[j] = H
                    J_fd[:, j] = (_point_at(kin, q + dq, link, p_local) - _point_at(kin, q - dq, link, p_local)) / (2 * H)
                _close(J, J_fd)
                assert kin.finger_of_link(link) == f.name


@pytest.mark.parametrize("s", [0.0, 0.2, 0.55, 0.9])
def test_fold_jacobian_matches_finite_differences(kin, hand_config, s):
    rng = np.random.default_rng(5)
    q = kin.angles_from_folds(s)
    for k, f in enumerate(hand_config.fingers):
        sl = kin.cable.finger_slice(f.name)
        r = kin.cable.joint_per_fold(f.name)
        dq = np.zeros(kin.n_joints)
        dq[sl] = r * H
        v = kin.fold_jacobian(f.name, q)
        v_fd = (kin.fingertip_positions(q + dq)[k] - kin.fingertip_positions(q - dq)[k]) / (2 * H)
        _close(v[:, None], v_fd[:, None])
        # the same through the per-joint Jacobian: J_i dtheta/ds
        np.testing.assert_allclose(v, kin.tip_jacobian(f.name, q)[:, sl] @ r, rtol=0, atol=1e-13)
        # a point fixed to the distal link
        link = f.link_names[-1]
        p_local = rng.uniform(-0.005, 0.01, 3)
        p = _point_at(kin, q, link, p_local)
        vp = kin.fold_jacobian(f.name, q, link=link, point=p)
        vp_fd = (_point_at(kin, q + dq, link, p_local) - _point_at(kin, q - dq, link, p_local)) / (2 * H)
        _close(vp[:, None], vp_fd[:, None])
        # and against Pinocchio's own point Jacobian (the chain is independent of it)
        np.testing.assert_allclose(vp, kin.point_jacobian(link, p, q)[:, sl] @ r, rtol=0, atol=1e-13)


def test_joint_chain_matches_pinocchio_on_every_link(kin):
    from handgrasp_ros.spatial import quat_to_matrix

    rng = np.random.default_rng(8)
    for _ in range(20):
        q = rng.uniform(0.0, 1.2, kin.n_joints)
        poses = kin.link_poses(q)
        by_name = dict(zip(kin.joint_names, q))
        for link in kin.link_names:
            _, p, qr = kin.tree.joint_frames(link, by_name)
            p, R = np.array(p), quat_to_matrix(qr)
            np.testing.assert_allclose(p, poses[link][:3, 3], rtol=0, atol=1e-14)
            np.testing.assert_allclose(R, poses[link][:3, :3], rtol=0, atol=1e-14)
            f = kin.finger_of_link(link)
            if f == "palm":
                continue
            point = p + R @ rng.uniform(-0.01, 0.01, 3)
            sl = kin.cable.finger_slice(f)
            ref = kin.point_jacobian(link, point, q)[:, sl] @ kin.cable.joint_per_fold(f)
            np.testing.assert_allclose(kin.fold_jacobian(f, q, link=link, point=point), ref, rtol=0, atol=1e-13)


def test_contact_and_grasp_nodes_do_not_load_pinocchio():
    """Their work needs no FK: the fold Jacobians come from the URDF chain (-24 MB resident each);
    grasp_node needs no collision library either (coal: ~30 MB)."""
    import subprocess
    import sys

    code = ("import sys; import handgrasp_ros.nodes.contact_node, handgrasp_ros.nodes.grasp_node; "
            "from handgrasp_ros.kinematics import HandKinematics; from handgrasp_ros.evaluation import fold_jacobians; "
            "from handgrasp_ros.objects import sphere; from handgrasp_ros.contacts import close_hand; "
            "import numpy as np; kin = HandKinematics(); obj = sphere(0.03, pose=np.eye(4)); "
            "kin.fold_jacobian('index', kin.angles_from_folds(0.3)); "
            "print('pinocchio' in sys.modules, 'osqp' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False"]
    code = "import sys; import handgrasp_ros.nodes.grasp_node; print('coal' in sys.modules, 'pinocchio' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False"]


def _rss_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_fingertip_pose_message_is_fk_and_does_not_leak(kin):
    """The one Pose conversion (ros/pose_msg.py: kinematics_node, plan_msgs): the FK rotation as a
    unit quaternion (w >= 0), and no memory kept per call (pin.Quaternion(R).coeffs() kept 80 B per
    call: 8 MB per 100,000 here)."""
    from handgrasp_ros.ros.pose_msg import pose_msg as _pose

    rng = np.random.default_rng(3)
    for s in rng.uniform(0, 1, 20):
        for T in kin.fingertip_poses(kin.angles_from_folds(float(s))):
            p = _pose(T)
            x, y, z, w = p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w
            assert w >= 0 and abs(x * x + y * y + z * z + w * w - 1) < 1e-12
            R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
            np.testing.assert_allclose(R, T[:3, :3], atol=1e-12)
            np.testing.assert_allclose([p.position.x, p.position.y, p.position.z], T[:3, 3], atol=0)
    T = kin.fingertip_poses(kin.angles_from_folds(0.5))[1]
    for _ in range(20000):  # warm up the allocator
        _pose(T)
    before = _rss_bytes()
    for _ in range(100000):
        _pose(T)
    assert _rss_bytes() - before < 1_000_000
