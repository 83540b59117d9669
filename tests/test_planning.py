"""The grasp planner: plans that hold, reasons when nothing holds, distinct admissible candidates,
hold probability, the command line."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from handgrasp_ros.evaluation import evaluate_grasp
from handgrasp_ros.exceptions import PlanningError
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.objects.spec import load_object
from handgrasp_ros.planning import PlanOptions, hold_probability, plan_grasps, pose_distance
from handgrasp_ros.settings import GraspSettings
from tests.conftest import REPO

# the planner's mechanics on the weak verdict (~5x faster to plan); the planner on the produced
# verdict: test_holding
THUMB_UP = GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="weak")  # the demo's hand orientation
PALM_DOWN = GraspSettings(gravity_direction=(0.0, 0.0, -1.0), stability="weak")
FAST = PlanOptions(robust_top=0)

CUP = {"shape": "cylinder", "radius": 0.035, "length": 0.10, "mass": 0.2, "name": "cup"}
BOX = {"shape": "box", "size": [0.05, 0.09, 0.05], "density": 1000.0, "name": "box"}


def _check_holds(kin, plan, settings):
    """The best candidate, re-evaluated from its pose alone, holds in limit with the same tension."""
    assert plan.holds and plan.reason_code == "ok"
    best = plan.best
    ev = evaluate_grasp(kin, plan_object(plan, best), settings)
    assert ev.result.holds and ev.result.reason_code.value == "ok"
    assert ev.result.tension.total_N == pytest.approx(best.tension_N, rel=1e-6, abs=1e-9)
    assert ev.result.tension.total_N <= settings.fatigue_free_fraction * settings.wearer_max_cable_force_N


def plan_object(plan, cand):
    return cand.evaluation.object.with_pose(cand.pose)


@pytest.mark.parametrize("spec", [CUP, BOX], ids=["cup", "box"])
def test_plans_a_holding_in_limit_grasp_without_a_pose(kin, spec):
    obj = load_object(spec)
    plan = plan_grasps(kin, obj, THUMB_UP, 150, FAST)
    _check_holds(kin, plan, THUMB_UP)
    assert plan.first_hold_evaluation is not None and plan.first_hold_evaluation <= plan.evaluations


def test_plans_the_tennis_ball(kin, ycb_root):
    obj = load_object({"shape": "ycb", "mesh_path": str(ycb_root / "YcbTennisBall")})
    plan = plan_grasps(kin, obj, THUMB_UP, 150, FAST)
    _check_holds(kin, plan, THUMB_UP)


def test_planned_cup_needs_less_pull_than_the_hand_tuned_demo_pose(kin):
    tuned = load_object({**CUP, "position": [0.045, 0.0, -0.06], "orientation_rpy": [math.pi / 2, 0.0, 0.0]})
    t_tuned = evaluate_grasp(kin, tuned, THUMB_UP).result.tension.total_N
    plan = plan_grasps(kin, load_object(CUP), THUMB_UP, 150, FAST)
    assert plan.best.tension_N < t_tuned


def test_candidates_are_ranked_and_distinct(kin):
    obj = load_object(BOX)
    opts = PlanOptions(top=8, robust_top=0, min_distance_m=0.006, rank="tension")
    plan = plan_grasps(kin, obj, THUMB_UP, 120, opts)
    keys = [c.key for c in plan.candidates]
    assert keys == sorted(keys, reverse=True)
    assert len(plan.candidates) == 8
    L = obj.characteristic_length
    for i, a in enumerate(plan.candidates):
        for b in plan.candidates[:i]:
            assert pose_distance(a, b, L) >= 0.006
    holding = [c for c in plan.candidates if c.holds]
    assert all(c.tension_N >= plan.best.tension_N - 0.01 * plan.limit_N for c in holding)


def test_rank_robust_and_epsilon_reorder_the_same_kept_candidates(kin):
    """--rank robust / epsilon change only the order of the kept candidates: holding ones first,
    then by hold probability (robust) or by epsilon (epsilon)."""
    obj = load_object(CUP)
    opts = {r: PlanOptions(top=6, robust_top=6, robust_samples=6, fresh_samples=6, rank=r)
            for r in ("tension", "robust", "epsilon", "wearer")}
    plans = {r: plan_grasps(kin, obj, THUMB_UP, 100, o) for r, o in opts.items()}

    def poses(plan):
        return sorted(tuple(np.round(c.pose, 12).ravel()) for c in plan.candidates)

    assert poses(plans["robust"]) == poses(plans["tension"]) == poses(plans["epsilon"]) == poses(plans["wearer"])
    for rank, value in (("robust", lambda c: c.selection_probability),
                        ("epsilon", lambda c: c.evaluation.result.epsilon or 0.0)):
        held = [c.holds for c in plans[rank].candidates]
        assert held == sorted(held, reverse=True), rank  # holding candidates first
        values = [value(c) for c in plans[rank].candidates if c.holds]
        assert len(values) >= 2 and values == sorted(values, reverse=True), (rank, values)
    hp = [c.selection_probability for c in plans["robust"].candidates if c.holds]
    assert hp[0] >= max(c.selection_probability for c in plans["tension"].candidates if c.holds)


def test_rank_wearer_puts_robust_grasps_first_then_the_least_safe_pull(kin):
    """rank wearer: holding ones first; among them those whose hold probability reaches the floor,
    by the worst pull among their perturbed presentations that hold (unbinned), then the rest by
    probability; tension-rank order is a different order of the same candidates."""
    obj = load_object(BOX)
    floor = 0.7
    plan = plan_grasps(kin, obj, THUMB_UP, 120, PlanOptions(top=8, robust_top=8, robust_samples=8, fresh_samples=8,
                                                            rank="wearer", probability_floor=floor))
    held = [c for c in plan.candidates if c.holds]
    assert [c.holds for c in plan.candidates] == sorted((c.holds for c in plan.candidates), reverse=True)
    robust = [c for c in held if c.selection_probability >= floor]
    fragile = [c for c in held if c.selection_probability < floor]
    assert robust and held[:len(robust)] == robust
    safe = [c.selection_worst_tension_N for c in robust]
    assert safe == sorted(safe)
    p = [c.selection_probability for c in fragile]
    assert p == sorted(p, reverse=True)
    # the safe pull is the worst of the perturbed presentations, at least the nominal pull
    assert all(c.selection_worst_tension_N >= c.tension_N - 1e-9 for c in robust)


def test_reported_hold_probability_is_from_fresh_draws_with_its_wilson_interval(kin):
    """The reported probability is not the one that ranked the candidate: it is recomputed on
    independent draws (fresh_seed), with its 95 % Wilson interval."""
    from handgrasp_ros.planning.robustness import fresh_seed, wilson_interval

    obj = load_object(CUP)
    opts = PlanOptions(top=4, robust_top=4, robust_samples=10, fresh_samples=12, seed=3)
    plan = plan_grasps(kin, obj, THUMB_UP, 80, opts)
    scored = [c for c in plan.candidates if c.holds and c.selection_probability is not None]
    assert scored
    for c in scored:
        # the draws of one index i of the kept order: seed + i for the ranking, fresh_seed(seed + i) reported
        matches = [i for i in range(4)
                   if hold_probability(kin, obj, c, THUMB_UP, 10, seed=3 + i).probability == c.selection_probability
                   and hold_probability(kin, obj, c, THUMB_UP, 12, seed=fresh_seed(3 + i)).probability == c.hold_probability]
        assert matches, (c.selection_probability, c.hold_probability)
        k = round(c.hold_probability * 12)
        assert c.hold_probability_ci95 == pytest.approx(wilson_interval(k, 12))
    # closed forms of the Wilson interval at the ends: n / (n + z^2) and z^2 / (n + z^2)
    z2 = 1.959963984540054 ** 2
    assert wilson_interval(25, 25)[0] == pytest.approx(25 / (25 + z2)) and wilson_interval(25, 25)[1] == pytest.approx(1.0)
    assert wilson_interval(0, 25) == pytest.approx((0.0, z2 / (25 + z2)))
    lo, hi = wilson_interval(18, 25)  # p = 0.72: textbook (0.524, 0.857)
    assert (lo, hi) == pytest.approx((0.5242, 0.8572), abs=1e-3)


def test_raw_samples_count_presentations_into_the_palm_as_not_holding(kin):
    """push_out=False judges each perturbed presentation where it falls: a grasp against the palm
    loses the samples that moved into it, which the push-out would have saved."""
    obj = load_object(CUP)
    plan = plan_grasps(kin, obj, THUMB_UP, 80, FAST)
    pushed = hold_probability(kin, obj, plan.best, THUMB_UP, 20, seed=1)
    raw = hold_probability(kin, obj, plan.best, THUMB_UP, 20, seed=1, push_out=False)
    assert raw.probability < pushed.probability


def _sphere(rot=None):
    m = trimesh.creation.icosphere(subdivisions=2, radius=0.03)
    T = np.eye(4)
    T[:3, :3] = np.eye(3) if rot is None else rot
    m.apply_transform(T)
    return GraspObject.from_parts("sphere", [m])


def test_sphere_plans_agree_under_rotation_of_the_sphere(kin):
    a = plan_grasps(kin, _sphere(), PALM_DOWN, 150, FAST)
    b = plan_grasps(kin, _sphere(Rotation.from_rotvec([0.3, 1.1, -0.7]).as_matrix()), PALM_DOWN, 150, FAST)
    assert a.holds and b.holds
    assert b.best.tension_N == pytest.approx(a.best.tension_N, rel=0.1)


def test_a_box_wider_than_the_hand_gets_the_aperture_reason(kin):
    plan = plan_grasps(kin, load_object({"shape": "box", "size": [0.25, 0.25, 0.25]}), THUMB_UP, 60, FAST)
    assert not plan.holds and plan.reason_code == "wider_than_aperture"
    # aperture: thumb tip to the farthest open fingertip, computed here from the config
    tips = kin.fingertip_positions(np.zeros(kin.n_joints))
    names = [f.name for f in kin.config.fingers]
    t = tips[names.index("thumb")]
    aperture = max(np.linalg.norm(tips[i] - t) for i, n in enumerate(names) if n != "thumb")
    assert plan.aperture_m == pytest.approx(aperture)
    assert plan.min_width_m == pytest.approx(0.25)
    assert f"{aperture:.3f} m" in plan.reason and "0.250 m" in plan.reason


def test_a_3kg_can_gets_the_over_limit_reason_with_the_best_tension(kin):
    can = {"shape": "cylinder", "radius": 0.033, "length": 0.10, "mass": 3.0}
    plan = plan_grasps(kin, load_object(can), PALM_DOWN, 120, FAST)
    assert not plan.holds and plan.reason_code == "tension_over_limit"
    assert plan.best_over_limit_N > plan.limit_N == pytest.approx(40.0)
    over = [c.tension_N for c in plan.candidates if c.tier == 2]
    assert plan.best_over_limit_N == pytest.approx(min(over))
    assert f"best {plan.best_over_limit_N:.1f} N of 40.0 N" in plan.reason
    # the best over-limit pose, judged alone, needs that tension
    best = min((c for c in plan.candidates if c.tier == 2), key=lambda c: c.tension_N)
    ev = evaluate_grasp(kin, plan_object(plan, best), PALM_DOWN)
    assert ev.result.reason_code.value == "tension_over_limit"
    assert ev.result.tension.total_N == pytest.approx(plan.best_over_limit_N, rel=1e-6)


def _open_hand_meshes(kin, shrink=2e-4):
    """The open hand as trimesh capsules and a box, built from the config (not the URDF parser)."""
    cfg = kin.config
    meshes = [trimesh.creation.box(extents=np.asarray(cfg.palm_size) - 2 * shrink)]
    for f in cfg.fingers:
        R0 = f.rotation() if callable(getattr(f, "rotation", None)) else Rotation.from_euler("xyz", f.base_rpy).as_matrix()
        p = np.asarray(f.base_xyz, dtype=float)
        for length, radius in zip(f.link_lengths, f.link_radii):
            end = p + R0 @ np.array([length, 0.0, 0.0])
            cap = trimesh.creation.capsule(height=length, radius=radius - shrink, count=[16, 16])
            # trimesh's capsule runs along z from 0 to height... centre it on the segment
            cap.apply_translation(-cap.bounds.mean(axis=0))
            z = (end - p) / length
            T = np.eye(4)
            T[:3, :3] = trimesh.geometry.align_vectors([0, 0, 1], z)[:3, :3]
            T[:3, 3] = 0.5 * (p + end)
            cap.apply_transform(T)
            meshes.append(cap)
            p = end
    return meshes


def _overlaps(hand_meshes, obj):
    cm = trimesh.collision.CollisionManager()
    for i, m in enumerate(hand_meshes):
        cm.add_object(f"h{i}", m)
    return any(cm.in_collision_single(part) for part in obj.parts_in_palm())


def test_candidates_never_overlap_the_open_hand(kin):
    hand = _open_hand_meshes(kin)
    obj = load_object({"shape": "polyhedron", "seed": 2003, "scale": [0.03, 0.045, 0.03]})
    # the independent check sees an overlap where there is one
    assert _overlaps(hand, obj.with_pose(np.eye(4)))
    plan = plan_grasps(kin, obj, THUMB_UP, 120, PlanOptions(top=20, robust_top=0, min_distance_m=0.003))
    assert plan.candidates and all(c.admissible for c in plan.candidates)
    for c in plan.candidates:
        assert not _overlaps(hand, obj.with_pose(c.pose)), c.to_dict()


def test_hold_probability_one_when_robust_below_one_at_the_edge(kin):
    from handgrasp_ros.planning.candidate import evaluate_presentation

    # robust: the cup wrapped by the fingers (the demo's pose), mu 1, a 200 N fatigue-free limit
    cup = load_object({**CUP, "position": [0.045, 0.0, -0.06], "orientation_rpy": [math.pi / 2, 0.0, 0.0]})
    grippy = THUMB_UP.with_(mu=1.0, wearer_max_cable_force_N=1000.0)
    cand = evaluate_presentation(kin, cup, cup.centroid_palm, cup.pose[:3, :3], grippy)
    assert cand.holds
    for seed in (0, 3):
        robust = hold_probability(kin, cup, cand, grippy, 25, seed=seed)
        assert robust.probability == 1.0 and robust.holding == 25
        assert robust.worst_tension_N == pytest.approx(max(robust.tensions_N))
    # the same presentation with the limit 1 % above its tension: at the edge of holding
    edge = grippy.with_(wearer_max_cable_force_N=1.01 * cand.tension_N / grippy.fatigue_free_fraction)
    assert evaluate_presentation(kin, cup, cup.centroid_palm, cup.pose[:3, :3], edge).holds
    at_edge = hold_probability(kin, cup, cand, edge, 25)
    assert at_edge.probability < 1.0
    limit = edge.fatigue_free_fraction * edge.wearer_max_cable_force_N
    assert at_edge.holding == sum(t <= limit for t in at_edge.tensions_N)
    # without perturbation it holds every time: the perturbations make the difference
    assert hold_probability(kin, cup, cand, edge, 5, 0.0, 0.0, 0.0).probability == 1.0


@pytest.mark.parametrize("kwargs, message", [
    ({"budget": 0}, "budget"),
    ({"options": PlanOptions(sigma_mu=math.nan)}, "sigma_mu"),
    ({"options": PlanOptions(rank="best")}, "rank"),
    ({"options": PlanOptions(probability_floor=1.5)}, "probability_floor"),
    ({"options": PlanOptions(fresh_samples=0)}, "fresh_samples"),
    ({"options": PlanOptions(top=0)}, "top"),
])
def test_bad_plan_input_is_refused(kin, kwargs, message):
    obj = load_object(BOX)
    with pytest.raises(PlanningError, match=message):
        plan_grasps(kin, obj, THUMB_UP, **{"budget": 10, **kwargs})


def test_hold_probability_refuses_a_nan_sigma(kin):
    obj = load_object(BOX)
    plan = plan_grasps(kin, obj, THUMB_UP, 5, FAST)
    with pytest.raises(PlanningError, match="sigma_position_m"):
        hold_probability(kin, obj, plan.best, THUMB_UP, 5, sigma_position_m=math.nan)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "handgrasp_ros.cli.main", "plan", *args], capture_output=True,
                          text=True, cwd=REPO, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}, timeout=300)


def test_cli_json_plan_matches_the_core(kin):
    proc = _cli("box:size=0.05x0.09x0.05", "--gravity", "0", "-1", "0", "--budget", "60", "--top", "3",
                "--robust-top", "1", "--robust-samples", "5", "--fresh-samples", "7", "--stability", "weak", "--json")
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    # the ranking's 5 draws and the reported probability's 7 fresh ones
    assert d["holds"] and d["evaluations"] == 60 and d["robust_evaluations"] == 5 + 7 and len(d["candidates"]) == 3
    best = d["candidates"][0]
    obj = load_object({**BOX, "position": best["position_m"], "orientation_rpy": best["rpy_rad"]})
    ev = evaluate_grasp(kin, obj, THUMB_UP)
    assert ev.result.tension.total_N == pytest.approx(best["cable_tension_N"], rel=1e-5)
    # the forces behind the reported pull are the core's, contact by contact
    assert [f["link"] for f in best["contact_forces"]] == [c.link for c in ev.result.contacts]
    np.testing.assert_allclose([f["force_N"] for f in best["contact_forces"]], ev.result.contact_forces_N, atol=1e-6)
    assert best["hold_probability_ci95"][0] <= best["hold_probability"] <= best["hold_probability_ci95"][1]


def test_cli_table_says_why_nothing_holds():
    proc = _cli("box:size=0.25x0.25x0.25", "--budget", "20")
    assert proc.returncode == 0, proc.stderr
    assert "NOTHING HOLDS" in proc.stdout and "aperture" in proc.stdout


@pytest.mark.parametrize("args, message", [
    (("nothing_here.stl",), "does not exist"),
    (("box:size=0.05x0.05x0.05", "--budget", "0"), "--budget"),
    (("box:size=0.05x0.05x0.05", "--sigma-mu", "nan"), "--sigma-mu"),
    (("box:size=0.05x0.05x0.05", "--top", "0"), "top"),
    (("box:size=0.05x0.05x0.05", "--probability-floor", "1.5"), "probability_floor"),
])
def test_cli_bad_input_is_one_line(args, message):
    proc = _cli(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
