"""Cable model: body input -> fold -> joint angles, against Hwang 2025's closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handgrasp_ros.exceptions import CableInputError, JointStateError
from handgrasp_ros.hand.cable import CableModel
from handgrasp_ros.hand.profiles import fold_profile


@pytest.fixture
def cable(hand_config):
    return CableModel(hand_config)


@pytest.mark.parametrize("s", [0.0, 0.1, 0.37, 0.8, 1.0])
def test_cam_matches_hwang2025(cable, s):
    th1 = (math.pi / 2) * s
    th2 = 0.75 * th1
    th3 = 0.70 * th2
    np.testing.assert_allclose(cable.finger_joint_angles("index", s), [th1, th2, th3], atol=1e-15)
    np.testing.assert_allclose(cable.finger_joint_angles("thumb", s), [th1, th2], atol=1e-15)


def test_all_joints_order_and_per_finger_folds(cable, hand_config):
    q = cable.joint_angles({"thumb": 0.1, "index": 0.2, "middle": 0.3, "ring": 0.4, "pinky": 0.5})
    assert q.shape == (14,)
    names = hand_config.joint_names
    assert q[names.index("ring_mcp")] == pytest.approx(math.pi / 2 * 0.4)
    assert q[names.index("pinky_dip")] == pytest.approx(math.pi / 2 * 0.5 * 0.75 * 0.7)
    assert q[names.index("thumb_ip")] == pytest.approx(math.pi / 2 * 0.1 * 0.75)


def test_wrist_angle_to_fold(cable, hand_config):
    c = hand_config
    angle = 0.5
    cmd = cable.fold_from_wrist_angle(angle)
    assert cmd.s == pytest.approx(c.wrist_lever_arm * angle / c.full_fold_excursion)
    assert not cmd.clamped
    assert cable.wrist_angle_for_fold(cmd.s) == pytest.approx(angle)


def test_fold_clamping_is_reported(cable):
    high = cable.fold_from_wrist_angle(1.3)  # past full fold
    assert high.s == 1.0 and high.clamped and high.s_unclamped > 1.0
    low = cable.fold_from_excursion(-0.005)  # wrist extended: cable slack
    assert low.s == 0.0 and low.clamped and low.s_unclamped < 0.0


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), 10.0, -3.0, "x"])
def test_unphysical_wrist_angle_rejected(cable, bad):
    with pytest.raises(CableInputError):
        cable.fold_from_wrist_angle(bad)


def test_unphysical_excursion_rejected(cable):
    with pytest.raises(CableInputError, match="outside the physical range"):
        cable.fold_from_excursion(1.0)


def test_joint_angles_back_to_fold(cable):
    s, res = cable.fold_from_joint_angles("middle", cable.finger_joint_angles("middle", 0.42))
    assert s == pytest.approx(0.42, abs=1e-12) and res < 1e-12
    s, res = cable.fold_from_joint_angles("middle", [0.5, 0.0, 0.0])  # off the cam line
    assert res > 0.1
    with pytest.raises(JointStateError):
        cable.fold_from_joint_angles("middle", [0.1, 0.2])


def test_joint_per_fold_is_the_derivative(cable):
    h = 1e-6
    d = (cable.finger_joint_angles("ring", 0.5 + h) - cable.finger_joint_angles("ring", 0.5 - h)) / (2 * h)
    np.testing.assert_allclose(cable.joint_per_fold("ring"), d, rtol=1e-8)


def test_profiles():
    assert fold_profile("hold", 3.0, 4.0, 0.6) == 0.6
    assert fold_profile("ramp", 1.0, 4.0, 0.8) == pytest.approx(0.2)
    assert fold_profile("ramp", 9.0, 4.0, 0.8) == pytest.approx(0.8)
    assert fold_profile("sine", 2.0, 4.0, 1.0) == pytest.approx(1.0)
    with pytest.raises(CableInputError, match="unknown profile"):
        fold_profile("square", 0.0, 1.0, 1.0)
    with pytest.raises(CableInputError, match="amplitude"):
        fold_profile("hold", 0.0, 1.0, 1.5)
