"""The exact (NNLS) solver paths against the OSQP / LP references, and their certificates."""

import numpy as np
import pytest
import scipy.sparse as sp
from grasp_helpers import FINGERS, random_contacts

from handgrasp_ros.grasp import force_closure as fcm
from handgrasp_ros.grasp import grasp_map, gravity_wrench
from handgrasp_ros.grasp.cable_tension import _osqp_tension, tension_rows
from handgrasp_ros.grasp.contact_frame import contact_bases
from handgrasp_ros.grasp.contact_model import HARD_FINGER, SOFT_FINGER
from handgrasp_ros.grasp.equilibrium import _osqp_min_norm, cone_rows, min_norm_forces
from handgrasp_ros.grasp.ldp import polish, solve_qp


def _problem(seed, k=5, model=HARD_FINGER):
    rng = np.random.default_rng(seed)
    cs = random_contacts(k, rng)
    p = np.array([c.point for c in cs])
    n = np.array([c.normal for c in cs])
    return cs, grasp_map(p, n, np.zeros(3), model), contact_bases(n), gravity_wrench(0.2, rng.normal(size=3))


def test_exact_min_norm_matches_osqp_and_infeasibility_agrees():
    cone = HARD_FINGER.cone(0.5, 8)
    both = 0
    for seed in range(40):
        _, G, B, w = _problem(seed)
        ex = min_norm_forces(G, B, HARD_FINGER, cone, w)
        ref = _osqp_min_norm(G, B, HARD_FINGER, cone, w)
        if ref.status in ("solved", "primal infeasible"):
            assert ex.feasible == ref.feasible, seed
        if ex.feasible and ref.feasible:
            both += 1
            assert ex.residual_N <= 1e-6
            np.testing.assert_allclose(ex.f, ref.f, atol=1e-6)
    assert both >= 10


def test_exact_tension_matches_osqp_where_it_converges_and_polish_keeps_optimum():
    cone = HARD_FINGER.cone(0.5, 8)
    dx = {f: 0.02 for f in FINGERS}
    checked = 0
    for seed in range(30):
        cs, G, B, w = _problem(seed)
        J = np.array([0.01 * c.normal for c in cs])
        fingers = tuple(dict.fromkeys(c.finger for c in cs))
        R = tension_rows(B, 3, J, [c.finger for c in cs], fingers, dx)
        c = R.sum(axis=0)
        delta = 1e-6 * np.linalg.norm(c) / max(np.linalg.norm(w[:3]), 1.0)
        H = sp.vstack((cone_rows(cone, 5), sp.csr_matrix(-R)), format="csr")
        ex = solve_qp(G, -w, H, c, delta)
        if ex.status != "solved":
            continue
        xp = polish(G, -w, H, ex)
        np.testing.assert_allclose(G @ xp, -w, atol=1e-12)
        assert abs(c @ xp - c @ ex.x) <= 1e-8 * max(1.0, abs(c @ ex.x))
        ref = _osqp_tension(G, cone, 5, 3, w, R, c, delta)
        if ref.status == "solved":
            checked += 1
            # the exact optimum is never worse than OSQP's (within OSQP's tolerance)
            assert c @ ex.x <= c @ ref.x + 1e-7 * max(1.0, abs(c @ ref.x))
    assert checked >= 3


@pytest.mark.parametrize("model,k", [(HARD_FINGER, 3), (HARD_FINGER, 5), (SOFT_FINGER, 2), (HARD_FINGER, 2)])
def test_certificates_verify_and_agree_with_lp(model, k):
    cone = model.cone(0.5, 8)
    for seed in range(40):
        _, G, _, _ = _problem(100 + seed, k, model)
        W = fcm.primitive_wrenches(G, cone, k)
        Ws = fcm._normalise(W)
        rank_ok = fcm.wrench_rank(Ws) == 6
        lp_fc, lp_margin = fcm._force_closure_lp(Ws, rank_ok)
        v = fcm.certify(Ws)
        assert v is not None
        inside, t = v
        if inside:
            # a verified certificate: a strictly positive null vector exists, so t* >= t > 0
            assert 0 < t * Ws.shape[1] <= lp_margin * (1 + 1e-9) + 1e-12
        else:
            assert not lp_fc and t == 0.0
        fc, margin = fcm.force_closure(W)
        assert fc == lp_fc
        assert 0.0 <= margin <= 1.0


def test_undecided_certificate_falls_back_to_lp(monkeypatch):
    _, G, _, _ = _problem(3)
    W = fcm.primitive_wrenches(G, HARD_FINGER.cone(0.5, 8), 5)
    expected = fcm._force_closure_lp(fcm._normalise(W), fcm.wrench_rank(fcm._normalise(W)) == 6)
    monkeypatch.setattr(fcm, "certify", lambda *a, **kw: None)
    assert fcm.force_closure(W) == expected


def test_no_closure_certificate_is_a_separating_direction():
    # all primitive wrenches of contacts pushing along +x: the direction -x... separates
    G = np.hstack([np.eye(6)] * 2)
    W = np.hstack((G, np.eye(6)[:, :1]))  # 13 wrenches, all with w . e_1 >= 0 except none negative
    W[0] = np.abs(W[0])
    assert fcm.certify(fcm._normalise(W)) == (False, 0.0)
    assert fcm.force_closure(W) == (False, 0.0)
