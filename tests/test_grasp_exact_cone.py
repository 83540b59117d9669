"""The exact Coulomb cone (SOCP by Clarabel) and its confirmation of pyramid verdicts (issue 13 item 3).

Independent reference: a second formulation with the suite's exact NNLS solver (``ldp``), the
inscribed and the circumscribed m-facet pyramids at m = 512. The exact cone lies between them,
so its optimum lies between theirs (min-norm and least tension), and a grasp the circumscribed
pyramid cannot hold the exact cone cannot hold either; the two pyramids differ by
1 - cos(pi/512) ~ 2e-5 in apothem, so the bracket is tight. The exact-cone forces are checked
against the cone and the equilibrium here, in numpy.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp
from grasp_helpers import FINGERS, random_contacts

from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.grasp import analyse_grasp, grasp_map, gravity_wrench
from handgrasp_ros.grasp.cable_tension import min_tension_forces, tension_rows
from handgrasp_ros.grasp.contact_frame import contact_bases
from handgrasp_ros.grasp.contact_model import HARD_FINGER, SOFT_FINGER
from handgrasp_ros.grasp.equilibrium import block_diag_sparse, cone_rows, min_norm_forces
from handgrasp_ros.grasp.friction_cone import PyramidCone, pyramid_facets
from handgrasp_ros.grasp.ldp import solve_qp
from handgrasp_ros.objects.spec import load_object, parse_object_string

M = 512


def _pyramid(mu: float, m: int, circumscribed: bool) -> PyramidCone:
    """Hard-finger pyramid rows; circumscribed: apothem mu (contains the exact cone)."""
    A = pyramid_facets(mu / math.cos(math.pi / m) if circumscribed else mu, m)
    return PyramidCone(A=np.vstack((A, [[-1.0, 0.0, 0.0]])), edges=np.zeros((3, 0)))


def _problem(seed: int, k: int = 4):
    rng = np.random.default_rng(seed)
    cs = random_contacts(k, rng)
    p = np.array([c.point for c in cs])
    n = np.array([c.normal for c in cs])
    return cs, grasp_map(p, n, np.zeros(3), HARD_FINGER), contact_bases(n), gravity_wrench(0.2, rng.normal(size=3))


def _check_exact(eq, mu: float, G: np.ndarray, w: np.ndarray) -> None:
    fl = eq.f_local
    scale = max(1.0, float(np.abs(fl).max()))
    assert np.linalg.norm(G @ eq.f + w) <= 1e-6
    assert np.all(np.hypot(fl[:, 1], fl[:, 2]) <= mu * fl[:, 0] + 1e-7 * scale)
    assert np.all(fl[:, 0] >= -1e-7 * scale)


@pytest.mark.parametrize("mu", [0.3, 0.5, 1.0])
def test_exact_min_norm_between_inscribed_and_circumscribed_pyramids(mu):
    feasible = infeasible = 0
    for seed in range(60):
        _, G, B, w = _problem(300 + seed)
        ex = min_norm_forces(G, B, HARD_FINGER, HARD_FINGER.exact_cone(mu), w)
        inner = solve_qp(G, -w, cone_rows(_pyramid(mu, M, False), 4))
        outer = solve_qp(G, -w, cone_rows(_pyramid(mu, M, True), 4))
        if outer.status == "primal infeasible":
            assert ex.infeasible, seed
            infeasible += 1
            continue
        if inner.status == "solved":
            assert ex.feasible, seed
        if ex.feasible:
            feasible += 1
            assert ex.cone == "exact" and ex.solver == "clarabel"
            _check_exact(ex, mu, G, w)
            n = float(np.linalg.norm(ex.f))
            assert n >= np.linalg.norm(outer.x) * (1 - 1e-7) - 1e-9, seed
            if inner.status == "solved":
                assert n <= np.linalg.norm(inner.x) * (1 + 1e-7) + 1e-9, seed
    assert feasible >= 10 and infeasible >= 3, (feasible, infeasible)


def test_exact_least_tension_between_the_pyramids():
    mu = 0.5
    dx = {f: 0.02 for f in FINGERS}
    checked = 0
    for seed in range(30):
        cs, G, B, w = _problem(400 + seed, 5)
        J = np.array([0.01 * c.normal for c in cs])
        fo = [c.finger for c in cs]
        ex = min_tension_forces(G, B, HARD_FINGER, HARD_FINGER.exact_cone(mu), w, J, fo, dx,
                                wearer_max_cable_force_N=200.0, fatigue_free_fraction=0.2)
        fingers = tuple(dict.fromkeys(fo))
        R = tension_rows(B, 3, J, fo, fingers, dx)
        c = R.sum(axis=0)
        delta = ex.regularisation
        tot = {}
        for name, circ in (("inner", False), ("outer", True)):
            H = sp.vstack((cone_rows(_pyramid(mu, M, circ), 5), sp.csr_matrix(-R)), format="csr")
            s = solve_qp(G, -w, H, c, delta)
            tot[name] = None if s.status != "solved" else float(c @ s.x + 0.5 * delta * s.x @ s.x)
        if not ex.feasible:
            assert tot["inner"] is None, seed
            continue
        _check_exact(ex.equilibrium, mu, G, w)
        assert np.all(R @ ex.equilibrium.f >= -1e-7 * max(1.0, ex.total_N))
        if tot["inner"] is not None and tot["outer"] is not None:
            # the objective c'f + (delta/2)||f||^2 (its minimiser is unique) is bracketed
            checked += 1
            f = ex.equilibrium.f
            obj = float(c @ f + 0.5 * delta * f @ f)
            # the NNLS references at delta ~1e-6 carry a 1/delta-amplified round-off: their
            # rows are violated by up to ~5e-6 (relative), hence this tolerance
            tol = 1e-5 * max(1.0, abs(tot["inner"]))
            assert tot["outer"] - tol <= obj <= tot["inner"] + tol, seed
            assert ex.total_N == pytest.approx(obj, rel=1e-5)
    assert checked >= 5


def _evaluate(shape: str, mu: float, facets: int, gravity, cone: str, **kw):
    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics.model import HandKinematics

    spec = parse_object_string(shape)
    spec["position"] = [0.065, 0.0, -0.055]
    kin = HandKinematics(load_hand_config(None))
    return evaluate_grasp(kin, load_object(spec),
                          GraspSettings(mu=mu, cone_facets=facets, gravity_direction=gravity, cone=cone, stability="weak", **kw)).result


def test_issue_sphere_least_tension_pyramid_over_limit_exact_holds():
    # issue 13's case, 4 facets, mu 0.3. Its figures (an independent SOCP: pyramid 58.99 N, exact
    # cone 32.35 N) were taken on the icosphere the sphere used to be; on the analytic sphere the
    # contacts move and the figures are 60.70 / 31.56 N. The exact value is checked independently
    # below: the 1024-facet pyramid's least tension converges to it from above.
    pyr = _evaluate("sphere:radius=0.03", 0.3, 4, (0, 0, -1), "pyramid", wearer_max_cable_force_N=5000.0)
    assert pyr.cone_decided == "pyramid" and pyr.tension.total_N == pytest.approx(60.70, abs=0.01)
    ex = _evaluate("sphere:radius=0.03", 0.3, 4, (0, 0, -1), "exact")
    assert ex.cone_decided == "exact" and ex.tension.total_N == pytest.approx(31.56, abs=0.01)
    # with the default 40 N limit the pyramid says "over the limit"; the exact cone overturns it
    r = _evaluate("sphere:radius=0.03", 0.3, 4, (0, 0, -1), "pyramid")
    assert r.pyramid_reason_code.value == "tension_over_limit"
    assert r.holds and r.reason_code.value == "ok" and r.cone_decided == "exact" and r.solver == "clarabel"
    assert r.tension.total_N == pytest.approx(ex.tension.total_N, rel=1e-6)
    # and the least tension converges to the exact one as the pyramid's facets grow
    fine = _evaluate("sphere:radius=0.03", 0.3, 1024, (0, 0, -1), "pyramid", wearer_max_cable_force_N=5000.0)
    assert fine.cone_decided == "pyramid"
    assert 0 <= fine.tension.total_N - ex.tension.total_N <= 1e-3 * ex.tension.total_N


def test_issue_box_pyramid_cannot_hold_exact_cone_holds():
    r = _evaluate("box:size=0.05x0.09x0.05", 1.0, 8, (0, 0, -1), "pyramid")
    assert r.pyramid_reason_code.value == "gravity_not_resistible"
    assert r.cone_decided == "exact" and r.equilibrium.feasible and r.equilibrium.cone == "exact"
    G_f = sum(np.asarray(cf.force_N) for cf in r.forces)  # the contact forces balance gravity
    np.testing.assert_allclose(G_f, -r.w_ext[:3], atol=1e-6)
    fl = r.equilibrium.f_local
    assert np.all(np.hypot(fl[:, 1], fl[:, 2]) <= 1.0 * fl[:, 0] + 1e-7 * np.abs(fl).max())
    # holding needs a cable force far beyond the wearer's: the verdict is "over the limit", decided on the exact cone
    assert r.reason_code.value == "tension_over_limit" and r.tension.equilibrium.cone == "exact"


def test_pyramid_holds_needs_no_confirmation_and_soft_finger_exact():
    cs, G, B, w = _problem(3, 5)
    r = analyse_grasp(cs, np.zeros(3), 0.05, mu=0.8)
    if r.holds:
        assert r.cone_decided == "pyramid" and r.timings_s["exact_confirmation"] == 0.0
    # soft finger on the exact cone: |m_n| <= gamma f_n holds, and it is never worse than the pyramid
    rng = np.random.default_rng(9)
    for _ in range(10):
        cs = random_contacts(3, rng)
        pr = analyse_grasp(cs, np.zeros(3), 0.05, mu=0.5, model="soft_finger", cone="pyramid")
        ex = analyse_grasp(cs, np.zeros(3), 0.05, mu=0.5, model="soft_finger", cone="exact")
        if pr.equilibrium.feasible and pr.cone_decided == "pyramid":
            assert ex.equilibrium.feasible
            assert np.linalg.norm(ex.equilibrium.f) <= np.linalg.norm(pr.equilibrium.f) * (1 + 1e-7)
        if ex.equilibrium.feasible:
            fl = ex.equilibrium.f_local
            assert np.all(np.abs(fl[:, 3]) <= SOFT_FINGER.gamma * fl[:, 0] + 1e-7 * max(1.0, np.abs(fl).max()))


def test_bad_cone_is_refused_and_cli_option():
    cs, *_ = _problem(1)
    with pytest.raises(GraspInputError, match="cone must be one of"):
        analyse_grasp(cs, np.zeros(3), 0.1, cone="circle")
    out = subprocess.run([sys.executable, "-m", "handgrasp_ros.cli.evaluate", "sphere:radius=0.03", "--cone", "round"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "--cone" in out.stderr
    out = subprocess.run([sys.executable, "-m", "handgrasp_ros.cli.evaluate", "sphere:radius=0.03", "--position", "0.065",
                          "0", "-0.055", "--gravity", "0", "0", "-1", "--mu", "0.3", "--cone-facets", "4", "--cone", "exact",
                          "--json"],
                         capture_output=True, text=True, timeout=120, check=True)
    import json

    d = json.loads(out.stdout)
    assert d["cone"] == "exact" and d["cone_decided"] == "exact" and d["tension"]["total_N"] == pytest.approx(31.56, abs=0.01)


def test_cone_rows_are_block_sparse_and_linear_in_k():
    A = HARD_FINGER.cone(0.5, 8).A
    H = block_diag_sparse(np.asarray(A), 3)
    dense = np.zeros((27, 9))
    for i in range(3):
        dense[9 * i: 9 * i + 9, 3 * i: 3 * i + 3] = A
    np.testing.assert_array_equal(H.toarray(), dense)
    big = cone_rows(HARD_FINGER.cone(0.5, 8), 100_000)  # 74.5 GiB dense; here ~ nnz x 12 bytes
    assert sp.issparse(big) and big.shape == (900_000, 300_000) and big.nnz == 100_000 * A.size
