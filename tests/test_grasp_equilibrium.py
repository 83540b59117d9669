"""Min-norm equilibrium (OSQP, inscribed pyramid) against an exact SOCP (Clarabel).

Bound used (derived in friction_cone.py): cone(mu cos(pi/m)) <= pyramid <= cone(mu), so
the pyramid optimum is sandwiched between the circular-cone optima:

    SOCP(mu) <= ||f_pyramid|| <= SOCP(mu cos(pi/m))

and the pyramid problem is feasible whenever the SOCP with mu cos(pi/m) is.
"""

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp
from grasp_helpers import random_contacts

from handgrasp_ros.grasp import grasp_map, gravity_wrench
from handgrasp_ros.grasp.contact_frame import contact_bases
from handgrasp_ros.grasp.contact_model import HARD_FINGER
from handgrasp_ros.grasp.equilibrium import min_norm_forces


def socp_min_norm(G, w, mu):
    """min ||f||^2, G f = -w, ||f_t|| <= mu f_n (true cones). Returns ||f|| or None."""
    n = G.shape[1]
    k = n // 3
    P = sp.csc_matrix(2 * np.eye(n))
    rows = [G]
    for i in range(k):
        S = np.zeros((3, n))
        S[:, 3 * i:3 * i + 3] = -np.diag([mu, 1.0, 1.0])
        rows.append(S)
    A = sp.csc_matrix(np.vstack(rows))
    b = np.concatenate((-w, np.zeros(3 * k)))
    cones = [clarabel.ZeroConeT(6)] + [clarabel.SecondOrderConeT(3)] * k
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-10
    sol = clarabel.DefaultSolver(P, np.zeros(n), A, b, cones, st).solve()
    if str(sol.status) != "Solved":
        return None
    return float(np.linalg.norm(np.array(sol.x)))


def setup(seed, k):
    rng = np.random.default_rng(seed)
    cs = random_contacts(k, rng)
    p = np.array([c.point for c in cs])
    n = np.array([c.normal for c in cs])
    G = grasp_map(p, n, np.zeros(3))
    d = rng.normal(size=3)
    w = gravity_wrench(rng.uniform(0.05, 0.5), d)
    return G, contact_bases(n), w


@pytest.mark.parametrize("m", [4, 8, 16])
def test_pyramid_against_exact_socp(m):
    mu = 0.5
    cone = HARD_FINGER.cone(mu, m)
    n_feasible = n_checked = 0
    for seed in range(60):
        k = 3 + seed % 3
        G, B, w = setup(seed, k)
        res = min_norm_forces(G, B, HARD_FINGER, cone, w)
        exact = socp_min_norm(G, w, mu)
        inner = socp_min_norm(G, w, mu * np.cos(np.pi / m))
        # well-conditioned cases (optimum < 50 x the load) must be found feasible
        if inner is not None and inner < 50 * np.linalg.norm(w[:3]):
            assert res.feasible, f"seed {seed}: inner SOCP feasible but pyramid QP says {res.status}"
        if not res.feasible:
            continue
        n_feasible += 1
        assert res.residual_N <= 1e-6
        fl = res.f_local
        tol = 1e-8 * np.abs(fl).max()  # CONE_TOL_REL of equilibrium.py
        assert np.all(np.hypot(fl[:, 1], fl[:, 2]) <= mu * fl[:, 0] + tol)
        assert np.all(fl[:, 0] >= -1e-9)
        norm = np.linalg.norm(res.f)
        assert exact is not None
        assert norm >= exact - 1e-6
        if inner is not None:
            n_checked += 1
            assert norm <= inner + 1e-6
    assert n_feasible >= 15 and n_checked >= 15


def test_osqp_fallback_has_no_memory_and_nnls_is_linear_in_w():
    """The OSQP fallback gives bit-identical answers whatever was solved before (issue 19: a
    cached, warm-started OSQP changed verdicts); the exact path is linear in w."""
    from handgrasp_ros.grasp.equilibrium import _osqp_min_norm

    G, B, w = setup(2, 5)
    G2, B2, w2 = setup(7, 5)
    cone = HARD_FINGER.cone(0.5, 8)
    a = _osqp_min_norm(G, B, HARD_FINGER, cone, 2 * w)
    _osqp_min_norm(G, B, HARD_FINGER, cone, w)  # same pattern and matrix, another load
    _osqp_min_norm(G2, B2, HARD_FINGER, cone, w2)  # same shape, another contact set
    b = _osqp_min_norm(G, B, HARD_FINGER, cone, 2 * w)
    assert a.status == b.status and a.iterations == b.iterations
    assert np.array_equal(a.f, b.f)
    r1 = min_norm_forces(G, B, HARD_FINGER, cone, w)
    r2 = min_norm_forces(G, B, HARD_FINGER, cone, 2 * w)
    assert r1.feasible and r2.feasible and r1.solver == "nnls"
    np.testing.assert_allclose(r2.f, a.f, atol=1e-7)
    np.testing.assert_allclose(r2.f, 2 * r1.f, atol=1e-7)  # linear in w
    np.testing.assert_allclose(G @ r2.f, -2 * w, atol=1e-6)
    np.testing.assert_allclose(r1.forces.sum(axis=0), -w[:3], atol=1e-6)


@pytest.mark.parametrize("broken, solver", [(("nnls",), "osqp"), (("nnls", "osqp"), "clarabel")])
def test_each_fallback_gives_the_nnls_forces(monkeypatch, broken, solver):
    """The min-norm QP's fallbacks, reached by making the solvers before them fail: each gives
    the forces the exact NNLS path gives and names itself in ``solver``."""
    from grasp_helpers import break_solvers

    from handgrasp_ros.grasp import equilibrium

    cone = HARD_FINGER.cone(0.5, 8)
    cases = [setup(seed, 3 + seed % 3) for seed in range(16)]
    ref = [min_norm_forces(G, B, HARD_FINGER, cone, w) for G, B, w in cases]
    break_solvers(monkeypatch, equilibrium, broken)
    n = 0
    for (G, B, w), r in zip(cases, ref):
        if not r.feasible:
            continue
        n += 1
        got = min_norm_forces(G, B, HARD_FINGER, cone, w)
        assert r.solver == "nnls" and got.feasible and got.solver == solver, (got.solver, got.status)
        np.testing.assert_allclose(got.f, r.f, atol=1e-5 * max(1.0, np.abs(r.f).max()))
        np.testing.assert_allclose(G @ got.f, -w, atol=1e-6)
    assert n >= 6


def test_gravity_wrench():
    w = gravity_wrench(0.2, (0, 0, -2.0))
    np.testing.assert_allclose(w, [0, 0, -0.2 * 9.80665, 0, 0, 0])
    w = gravity_wrench(1.0, (1, 0, 0), g=10.0, com_offset=(0, 0.1, 0))
    np.testing.assert_allclose(w, [10, 0, 0, 0, 0, -1.0], atol=1e-15)
