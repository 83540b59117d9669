"""Constrained FABRIK: 100 % of reachable targets, nearest configuration for unreachable ones,
projection of off-plane targets, and agreement with the Pinocchio DLS reference."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import minimize

from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.kinematics.dls import DlsSolver
from handgrasp_ros.kinematics.fabrik import FabrikSolver, IKResult

TOL = 1e-4


@pytest.fixture(scope="module")
def fabrik(hand_config):
    return FabrikSolver(hand_config, tolerance=TOL)


def _targets(fabrik, n, seed):
    """n targets from FK at random joint angles within limits (so all reachable), cycling fingers."""
    rng = np.random.default_rng(seed)
    names = list(fabrik.chains)
    out = []
    for i in range(n):
        c = fabrik.chains[names[i % len(names)]]
        th = rng.uniform(c.lo, c.hi)
        out.append((c.name, np.array(c.tip_palm(th)), th))
    return out


def test_every_reachable_target_is_reached_within_limits(fabrik, kin, hand_config):
    targets = _targets(fabrik, 10_000, seed=7)
    failures = []
    for name, t, _ in targets:
        r = fabrik.solve(name, t)
        c = fabrik.chains[name]
        assert len(r.angles) == c.n
        assert all(l <= a <= h for a, l, h in zip(r.angles, c.lo, c.hi)), (name, r.angles)
        err = float(np.linalg.norm(np.asarray(r.tip) - t))
        if not (r.reachable and err <= TOL and abs(err - r.residual) < 1e-12):
            failures.append((name, t, r))
        assert not r.projected and r.off_plane_distance < 1e-12
    assert not failures, f"{len(failures)} of {len(targets)} reachable targets missed, e.g. {failures[:3]}"
    # the reported tip is the Pinocchio fingertip of the returned angles
    for name, t, _ in targets[:50]:
        r = fabrik.solve(name, t)
        q = np.zeros(kin.n_joints)
        q[kin.cable.finger_slice(name)] = r.angles
        np.testing.assert_allclose(kin.fingertip_positions(q)[hand_config.finger_names.index(name)], r.tip, atol=1e-12)


def _true_distance(c, tu, tw, grid=40):
    """Distance (m) from (tu, tw) to the finger's reachable set: dense grid, then L-BFGS-B from its best cells."""
    L = np.asarray(c.L)
    axes = [np.linspace(l, h, grid) for l, h in zip(c.lo, c.hi)]
    TH = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, c.n)
    PHI = np.cumsum(TH, axis=1)
    d2 = ((L * np.cos(PHI)).sum(1) - tu) ** 2 + ((L * np.sin(PHI)).sum(1) - tw) ** 2

    def f(th):
        ph = np.cumsum(th)
        return ((L * np.cos(ph)).sum() - tu) ** 2 + ((L * np.sin(ph)).sum() - tw) ** 2

    best = math.sqrt(d2.min())
    for i in np.argsort(d2)[:8]:
        res = minimize(f, TH[i], method="L-BFGS-B", bounds=list(zip(c.lo, c.hi)), options={"ftol": 1e-20, "gtol": 1e-14})
        best = min(best, math.sqrt(max(res.fun, 0.0)))
    return best, math.sqrt(d2.min())


def _unreachable_targets(fabrik, seed):
    rng = np.random.default_rng(seed)
    out = []
    for c in fabrik.chains.values():
        for _ in range(12):  # outside the workspace: beyond full reach
            a = rng.uniform(-math.pi, math.pi)
            rad = c.reach * rng.uniform(1.05, 1.6)
            out.append((c, rad * math.cos(a), rad * math.sin(a)))
        for _ in range(12):  # behind the palm: would need negative flexion
            out.append((c, rng.uniform(0.3, 1.0) * c.reach, -rng.uniform(0.1, 0.5) * c.reach))
    return out


def test_unreachable_targets_give_the_nearest_configuration(fabrik):
    n_checked = 0
    for c, tu, tw in _unreachable_targets(fabrik, seed=11):
        d_true, d_grid = _true_distance(c, tu, tw)
        if d_true < 10 * TOL:
            continue  # a curled finger can reach a few such points; not an unreachable case
        target = c.to_palm(tu, tw)
        r = fabrik.solve(c.name, target)
        n_checked += 1
        assert not r.reachable
        assert all(l <= a <= h for a, l, h in zip(r.angles, c.lo, c.hi))
        assert r.residual <= d_grid + 1e-12  # at least as close as the dense grid
        assert r.residual == pytest.approx(d_true, abs=1e-6)  # the true distance to the reachable set
        assert r.residual == pytest.approx(float(np.linalg.norm(np.asarray(r.tip) - target)), abs=1e-12)
    assert n_checked >= 80


def test_off_plane_targets_are_projected_and_flagged(fabrik):
    for name, t, _ in _targets(fabrik, 200, seed=13):
        c = fabrik.chains[name]
        d = np.random.default_rng(len(name)).uniform(0.001, 0.02)
        lateral = np.asarray(c.axis)  # the finger's flexion axis, normal to its plane
        r = fabrik.solve(name, t + d * lateral)
        assert r.projected
        assert r.off_plane_distance == pytest.approx(d, abs=1e-12)
        assert r.reachable and r.residual <= TOL
        assert np.linalg.norm(np.asarray(r.tip) - t) <= TOL  # the tip reaches the projection


def test_dls_reference_agrees_on_a_sample(fabrik, kin):
    dls = DlsSolver(kin, tolerance=TOL)
    both = 0
    for name, t, th in _targets(fabrik, 250, seed=17):
        a = fabrik.solve(name, t)
        b = dls.solve(name, t)
        assert a.reachable
        c = fabrik.chains[name]
        assert all(l <= x <= h for x, l, h in zip(b.angles, c.lo, c.hi))
        if b.reachable:
            both += 1
            np.testing.assert_allclose(a.tip, b.tip, atol=2 * TOL)
            if c.n == 2 and th[1] > 0.2:  # a bent 2-link finger has one solution with flexion-only limits
                np.testing.assert_allclose(a.angles, b.angles, atol=1e-2)
    assert both >= 0.95 * 250


def test_result_is_frozen_and_inputs_are_checked(fabrik, hand_config):
    r = fabrik.solve("index", [0.1, 0.0285, -0.02])
    assert isinstance(r, IKResult) and r.finger == "index"
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.residual = 0.0  # type: ignore[misc]
    with pytest.raises(HandgraspError, match="unknown finger"):
        fabrik.solve("toe", [0, 0, 0])
    with pytest.raises(HandgraspError, match="not finite"):
        fabrik.solve("index", [float("nan"), 0, 0])
    with pytest.raises(HandgraspError):
        FabrikSolver(hand_config, tolerance=0.0)
    with pytest.raises(HandgraspError):
        FabrikSolver(hand_config, max_iterations=0)
    # a seed is honoured and clamped; the result is still a solution
    c = fabrik.chains["middle"]
    t = c.tip_palm([0.4, 0.9, 0.3])
    r2 = fabrik.solve("middle", t, seed=[-1.0, 5.0, 0.2])
    assert r2.reachable
    # the iteration cap is configurable: with one iteration FABRIK still ends in a valid answer
    one = FabrikSolver(hand_config, tolerance=TOL, max_iterations=1)
    assert one.solve("middle", t).reachable
