import numpy as np
import pytest
from grasp_helpers import PALM_DOWN, contact, equator_contacts

from handgrasp_ros.grasp import analyse_grasp, grasp_map
from handgrasp_ros.grasp.contact_model import FRICTIONLESS, HARD_FINGER, SOFT_FINGER
from handgrasp_ros.grasp.force_closure import force_closure, primitive_wrenches, wrench_rank


def _rot_normal(alpha, azimuth):
    """+z tilted by alpha towards azimuth."""
    return np.array([np.sin(alpha) * np.cos(azimuth), np.sin(alpha) * np.sin(azimuth), np.cos(alpha)])


def _antipodal(alpha, azimuth, mu, m, model):
    h = 0.02
    cs = [contact([0, 0, h], [0, 0, -1], "index"), contact([0, 0, -h], _rot_normal(alpha, azimuth), "thumb")]
    return analyse_grasp(cs, np.zeros(3), 0.1, PALM_DOWN, mu=mu, cone_facets=m, model=model, compute_epsilon=False)


@pytest.mark.parametrize("azimuth", [0.0, 0.3, 1.0, 2.5])
def test_antipodal_soft_fingers_closure_iff_mu_ge_tan_alpha(azimuth):
    # Nguyen: two soft-finger contacts are force closure iff the line joining them is inside
    # both friction cones, i.e. misalignment alpha < atan(mu). m = 64 makes the pyramid gap
    # (atan(mu) - atan(mu cos(pi/64)) = 3e-4 rad) smaller than the +-0.005 rad probe.
    mu = 0.5
    a = np.arctan(mu)
    assert _antipodal(a - 0.005, azimuth, mu, 64, "soft_finger").force_closure
    assert not _antipodal(a + 0.005, azimuth, mu, 64, "soft_finger").force_closure
    assert _antipodal(0.0, azimuth, mu, 8, "soft_finger").force_closure


def test_two_hard_fingers_never_closure_rank_5():
    r = _antipodal(0.0, 0.0, 0.5, 8, "hard_finger")
    assert not r.force_closure
    assert "5 of 6" in r.reason or "< 3" in r.reason


@pytest.mark.parametrize("k", [2, 3, 4, 5, 6])
def test_frictionless_never_closure_below_seven(k):
    rng = np.random.default_rng(k)
    cone = FRICTIONLESS.cone(0.0)
    for _ in range(20):
        p = rng.normal(size=(k, 3)) * 0.03
        n = rng.normal(size=(k, 3))
        n /= np.linalg.norm(n, axis=1)[:, None]
        W = primitive_wrenches(grasp_map(p, n, np.zeros(3), "frictionless"), cone, k)
        assert W.shape == (6, k)
        closure, margin = force_closure(W)
        assert not closure and margin == 0.0
        if k == 6:
            # the math, not a special case: W is invertible (rank 6) and only the LP rejects it
            assert wrench_rank(W) == 6


def test_frictionless_can_be_closure_with_many_contacts():
    # the same code path returns True when the math allows it (k >= 7, e.g. 12 random)
    rng = np.random.default_rng(0)
    cone = FRICTIONLESS.cone(0.0)
    found = 0
    for _ in range(50):
        k = 12
        p = rng.normal(size=(k, 3)) * 0.03
        n = rng.normal(size=(k, 3))
        n /= np.linalg.norm(n, axis=1)[:, None]
        closure, margin = force_closure(primitive_wrenches(grasp_map(p, n, np.zeros(3), "frictionless"), cone, k))
        if closure:
            found += 1
            assert 0 < margin <= 1
    assert found > 0


def test_three_contacts_on_equator_closure_and_equilibrium():
    r = analyse_grasp(equator_contacts(), np.zeros(3), 0.2, PALM_DOWN, mu=0.5)
    assert r.force_closure and 0 < r.force_closure_margin <= 1
    assert r.holds and r.equilibrium.residual_N <= 1e-6
    np.testing.assert_allclose(r.equilibrium.forces.sum(axis=0), [0, 0, 0.2 * 9.80665], atol=1e-6)
    assert r.epsilon is not None and r.epsilon > 0  # computed because force closure
    # mu = 0: frictionless on a sphere, never closure
    assert not analyse_grasp(equator_contacts(), np.zeros(3), 0.2, PALM_DOWN, mu=0.0).force_closure


def test_margin_invariant_under_torque_scaling():
    cs = equator_contacts()
    p = np.array([c.point for c in cs])
    n = np.array([c.normal for c in cs])
    cone = HARD_FINGER.cone(0.5, 8)
    W = primitive_wrenches(grasp_map(p, n, np.zeros(3)), cone, 3)
    W2 = W.copy()
    W2[3:] *= 100.0
    assert force_closure(W)[1] == pytest.approx(force_closure(W2)[1], rel=1e-6)


def test_soft_finger_primitive_count():
    cone = SOFT_FINGER.cone(0.5, 8)
    assert cone.edges.shape == (4, 16)
    assert np.all(cone.A @ cone.edges <= 1e-12)
