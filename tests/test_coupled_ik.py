"""Coupled solve: the fold whose fingertip is nearest a target, recovered from FK at random folds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.kinematics.coupled import CoupledSolver


@pytest.fixture(scope="module")
def coupled(hand_config):
    return CoupledSolver(hand_config)


def test_fold_targets_are_recovered(coupled, kin, hand_config):
    rng = np.random.default_rng(21)
    for i in range(500):
        k = i % 5
        f = hand_config.fingers[k]
        s = float(rng.uniform(0.0, 1.0)) if i >= 10 else (0.0, 1.0)[i % 2]
        target = kin.fingertip_positions(kin.angles_from_folds(s))[k]
        r = coupled.solve(f.name, target)
        assert abs(r.s - s) <= 1e-6, (f.name, s, r.s)
        assert r.distance <= 1e-7
        assert 0.0 <= r.s <= 1.0
        np.testing.assert_allclose(r.angles, kin.cable.finger_joint_angles(f.name, r.s), atol=1e-15)


def test_off_curve_target_gives_the_nearest_fold(coupled, hand_config):
    c = coupled.chains["index"]
    s_grid = np.linspace(0, 1, 20001)
    target = c.to_palm(0.06, 0.03)
    d = [math.dist(c.tip_palm(coupled.angles("index", s)), target) for s in s_grid]
    r = coupled.solve("index", target)
    assert r.distance <= min(d) + 1e-12
    assert r.distance == pytest.approx(math.dist(r.tip, target), abs=1e-15)
    # an off-plane target counts with its 3-D distance
    lateral = np.asarray(c.axis)
    r2 = coupled.solve("index", np.asarray(target) + 0.01 * lateral)
    assert r2.s == pytest.approx(r.s, abs=1e-8)
    assert r2.distance == pytest.approx(math.hypot(r.distance, 0.01), abs=1e-9)
    # a target beyond the open finger: s = 0
    assert coupled.solve("middle", coupled.chains["middle"].to_palm(0.2, 0.0)).s == pytest.approx(0.0, abs=1e-6)  # flat minimum at s = 0
    with pytest.raises(HandgraspError):
        coupled.solve("toe", target)
    with pytest.raises(HandgraspError):
        coupled.solve("index", [math.nan, 0, 0])
