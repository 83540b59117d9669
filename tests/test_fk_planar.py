"""Pinocchio fingertips against Hwang 2025's planar chain equations (1e-9 m)."""

from __future__ import annotations

import math

import numpy as np


def hwang2025_tip(finger, thetas):
    """seg_end = base + L (cos th, 0, -sin th), cumulative angles, in the finger frame, then placed on the palm."""
    p = np.zeros(3)
    cum = 0.0
    for L, th in zip(finger.link_lengths, thetas):
        cum += th
        p = p + L * np.array([math.cos(cum), 0.0, -math.sin(cum)])
    return np.asarray(finger.base_xyz) + finger.base_rotation() @ p


def test_fingertips_match_planar_chain_random_joints(kin, hand_config):
    rng = np.random.default_rng(42)
    for _ in range(500):
        q = np.concatenate([rng.uniform([l for l, _ in f.joint_limits], [h for _, h in f.joint_limits]) for f in hand_config.fingers])
        tips = kin.fingertip_positions(q)
        i = 0
        for k, f in enumerate(hand_config.fingers):
            np.testing.assert_allclose(tips[k], hwang2025_tip(f, q[i:i + f.n_joints]), atol=1e-9)
            i += f.n_joints


def test_hwang2025_index_finger_at_fold(kin, hand_config):
    """Hwang 2025's own numbers: L = 35, 25, 30 mm, th1 = (pi/2) s, th2 = 0.75 th1, th3 = 0.7 th2."""
    s = 0.6
    th1 = math.pi / 2 * s
    th2 = 0.75 * th1
    th3 = 0.7 * th2
    seg1 = np.array([0.035 * math.cos(th1), 0, -0.035 * math.sin(th1)])
    seg2 = seg1 + [0.025 * math.cos(th1 + th2), 0, -0.025 * math.sin(th1 + th2)]
    seg3 = seg2 + [0.030 * math.cos(th1 + th2 + th3), 0, -0.030 * math.sin(th1 + th2 + th3)]
    tip = kin.fingertip_positions(kin.angles_from_folds(s))[1]
    np.testing.assert_allclose(tip, np.asarray(hand_config.finger("index").base_xyz) + seg3, atol=1e-9)


def test_thumb_opposes_the_fingers(kin):
    """Closing the hand brings the thumb under the palm toward the fingers (+x) while they curl down (-z)."""
    open_tips = kin.fingertip_positions(kin.angles_from_folds(0.0))
    closed = kin.fingertip_positions(kin.angles_from_folds(0.5))
    assert closed[0, 0] > open_tips[0, 0] + 0.03  # thumb tip moves toward the fingers
    assert np.all(closed[1:, 2] < open_tips[1:, 2] - 0.03)  # fingers flex toward the palmar side
