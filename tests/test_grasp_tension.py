import numpy as np
import pytest
from grasp_helpers import PALM_DOWN, equator_contacts

from handgrasp_ros.grasp import analyse_grasp

DX = {"thumb": 0.02, "index": 0.02, "middle": 0.025}


def _js(cs):
    # each finger folds its contact point towards the object centre (inward) plus a twist
    return np.array([0.01 * c.normal + 0.004 * np.cross(c.normal, [0, 0, 1]) + 0.006 * np.array([0, 0, i - 1.0])
                     for i, c in enumerate(cs)])


def test_min_tension_not_above_min_norm_and_nonnegative():
    cs = equator_contacts()
    r = analyse_grasp(cs, np.zeros(3), 0.3, PALM_DOWN, j_s=_js(cs), dx_ds=DX)
    t = r.tension
    assert t is not None and t.feasible and r.holds
    assert all(v >= -1e-9 for v in t.tensions_N.values())
    assert all(v >= -1e-9 for v in t.min_norm_tensions_N.values())
    assert t.total_N <= t.min_norm_total_N + 1e-9
    assert t.equilibrium.residual_N <= 1e-6
    # virtual work on the min-norm forces, T_i = sum_{c on i} j_s_c . f_c / dx_ds_i, gives the reported tensions
    js = _js(cs)
    for f in DX:
        v = sum(float(js[i] @ r.equilibrium.forces[i]) for i, c in enumerate(cs) if c.finger == f) / DX[f]
        assert abs(v - t.min_norm_tensions_N[f]) < 1e-12
    assert t.limit_N == 40.0


def test_tension_over_limit_when_wearer_weaker():
    cs = equator_contacts()
    r = analyse_grasp(cs, np.zeros(3), 0.3, PALM_DOWN, j_s=_js(cs), dx_ds=DX, wearer_max_cable_force_N=0.5)
    assert not r.holds and r.reason_code.value == "tension_over_limit"
    assert "exceeds the wearer's fatigue-free limit 0.1 N (20% of 0 N)" in r.reason or "fatigue-free" in r.reason
    assert r.tension.ratio > 1


def test_palm_contact_carries_no_cable():
    cs = equator_contacts()
    from dataclasses import replace
    cs[2] = replace(cs[2], finger="palm", link="palm")
    r = analyse_grasp(cs, np.zeros(3), 0.3, PALM_DOWN, j_s=_js(cs), dx_ds=DX)
    assert set(r.tension.fingers) == {"thumb", "index"}


def test_min_tension_random_five_contacts():
    from grasp_helpers import FINGERS, random_contacts
    rng = np.random.default_rng(4)
    dx = {f: 0.02 for f in FINGERS}
    both = strict = 0
    for _ in range(60):
        cs = random_contacts(5, rng)
        js = np.array([0.01 * c.normal for c in cs]) + 0.003 * rng.normal(size=(5, 3))
        r = analyse_grasp(cs, np.zeros(3), 0.2, PALM_DOWN, j_s=js, dx_ds=dx, compute_epsilon=False)
        t = r.tension
        if t is None or not t.feasible or not np.isfinite(t.min_norm_total_N) or min(t.min_norm_tensions_N.values()) < 0:
            continue
        both += 1
        assert all(v >= -1e-9 for v in t.tensions_N.values())
        assert t.total_N <= t.min_norm_total_N + 1e-7 * max(1.0, t.min_norm_total_N)
        strict += t.total_N < 0.99 * t.min_norm_total_N
    assert both >= 5 and strict >= 1


def test_round_off_past_an_inactive_cone_row_is_polished_away(kin, repo):
    """The demo's box with its contacts rounded to float32 (as grasp_node receives them): the
    least-tension answer's amplified round-off (~4e-8 |f|) pushes a row the NNLS left inactive
    just past 0, beyond the 1e-8 verification; polishing onto it too keeps the exact answer
    (before: the OSQP fallback, which ran out of iterations: 'does not hold')."""
    import dataclasses
    from pathlib import Path

    import yaml

    import handgrasp_ros.grasp.cable_tension as ct
    from handgrasp_ros.evaluation import analyse_contacts, evaluate_grasp
    from handgrasp_ros.objects.spec import load_object
    from handgrasp_ros.settings import GraspSettings

    demo = yaml.safe_load((Path(repo) / "config" / "demo.yaml").read_text())
    settings = GraspSettings(gravity_direction=tuple(demo["gravity_direction"]), mu=demo["mu"], stability="weak")
    box = load_object(dict(next(s for s in demo["objects"] if s["name"] == "box")))
    ev = evaluate_grasp(kin, box, settings)
    from handgrasp_ros.contacts.surface import nearest_surface_point

    part = box.parts_in_palm()[0]
    # the contacts as they were when this was found: at the box's edges the mean of the faces'
    # normals (with the capsule normals of issue 13 this box is a grasp that does not hold)
    c64 = [c if c.feature == "face" else dataclasses.replace(c, normal=nearest_surface_point(
        c.point, np.asarray(part.triangles), np.asarray(part.face_normals)).inward_normal) for c in ev.result.contacts]
    exact = analyse_contacts(kin, box, c64, ev.angles, settings)
    c32 = []
    for c in c64:
        n = c.normal.astype(np.float32).astype(float)
        c32.append(dataclasses.replace(c, point=c.point.astype(np.float32).astype(float), normal=n / np.linalg.norm(n)))
    fallbacks = []
    orig = ct._osqp_tension
    ct._osqp_tension = lambda *a, **k: fallbacks.append(1) or orig(*a, **k)
    try:
        r = analyse_contacts(kin, box, c32, ev.angles, settings)
    finally:
        ct._osqp_tension = orig
    assert not fallbacks and r.holds and r.tension.feasible
    assert exact.holds and r.tension.total_N == pytest.approx(exact.tension.total_N, rel=1e-4)


@pytest.mark.parametrize("broken, solvers", [(("nnls",), ("osqp", "clarabel")), (("nnls", "osqp"), ("clarabel",))])
def test_each_fallback_gives_the_least_tension(monkeypatch, broken, solvers):
    """The least-tension QP's fallbacks, reached by making the solvers before them fail: the
    verdict, the tensions and the forces are the exact NNLS path's, and ``solver`` names the
    one that decided. OSQP decides some (its answer verified); on most it runs out of
    iterations here (the cost is c / delta, delta ~5e-7) and Clarabel decides."""
    from grasp_helpers import FINGERS, break_solvers, random_contacts

    from handgrasp_ros.grasp import cable_tension

    rng = np.random.default_rng(4)
    dx = {f: 0.02 for f in FINGERS}
    cases = [(cs := equator_contacts(), _js(cs), DX)]
    for _ in range(30):
        cs = random_contacts(5, rng)
        cases.append((cs, np.array([0.01 * c.normal for c in cs]) + 0.003 * rng.normal(size=(5, 3)), dx))
    ref = [analyse_grasp(cs, np.zeros(3), 0.3, PALM_DOWN, j_s=js, dx_ds=d, compute_epsilon=False) for cs, js, d in cases]
    break_solvers(monkeypatch, cable_tension, broken)
    n, decided = 0, {}
    for (cs, js, d), r in zip(cases, ref):
        if r.tension is None or not r.tension.feasible:
            continue
        n += 1
        got = analyse_grasp(cs, np.zeros(3), 0.3, PALM_DOWN, j_s=js, dx_ds=d, compute_epsilon=False)
        t, t0 = got.tension, r.tension
        assert t0.equilibrium.solver == "nnls" and t.feasible and t.equilibrium.solver in solvers
        decided[t.equilibrium.solver] = decided.get(t.equilibrium.solver, 0) + 1
        assert got.holds == r.holds and got.reason_code == r.reason_code
        scale = max(1.0, t0.total_N)
        assert t.total_N == pytest.approx(t0.total_N, abs=1e-5 * scale)
        for f in t0.fingers:
            assert t.tensions_N[f] == pytest.approx(t0.tensions_N[f], abs=1e-5 * scale)
        np.testing.assert_allclose(t.equilibrium.f, t0.equilibrium.f, atol=1e-4 * max(1.0, np.abs(t0.equilibrium.f).max()))
    assert n >= 6 and set(decided) == set(solvers), decided  # each solver of the chain decided some
