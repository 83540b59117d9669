"""The verdict on the forces the hand produces (handgrasp_ros.holding) on the real hand, checked
against the weak verdict it replaces and against the dynamic check."""

import numpy as np
import pytest

from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
from handgrasp_ros.grasp.produced import SETTLE_LIMIT_M, SETTLE_LIMIT_RAD
from handgrasp_ros.holding import NARROW_PULL_RANGE, SLIPS_AT_EVERY_PULL, forces_at_pull, near_links
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.spec import load_object, parse_object_string, pose_from_position_rpy
from handgrasp_ros.simulation.grasp_check import simulate_evaluation

THUMB_UP = GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="weak")
PRODUCED = THUMB_UP.with_(stability="produced")

#: Grasps the weak verdict says hold (with < 0.3 N of cable) that drop in the dynamic check at every
#: pull: the three reproducers of the "holds means holds" issue.
WEAK_ONLY = [
    ("sphere:radius=0.03", (0.04006, 0.00747, -0.04279), (0.36655, -0.28463, -1.22265)),
    ("polyhedron:seed=7,scale=0.03x0.045x0.03", (0.04604, 0.00368, -0.06585), (-1.38909, 0.82997, 0.54679)),
    ("capsule:radius=0.02,length=0.06", (0.05593, 0.00671, -0.04832), (2.72298, -1.25998, -2.27188)),
]
#: A grasp of a held-out polyhedron (the agreement benchmark's seed 9003, the planner's #2) that the
#: produced forces hold from ~1 N.
HELD = ("polyhedron:seed=9003,scale=0.0427x0.0375x0.0245", (0.038461978179916825, 0.015133847718558191, -0.036135288157463266),
        (2.5589723847109216, 0.9134421838989707, -1.0790321442783988))

#: The planner's #5 for the tuning set's polyhedron 9002: the produced forces used to hold it only
#: between ~1.22 and ~1.32 N (before the settle limit: now nowhere); the dynamic check drops it at
#: every pull.
SLIVER = ("polyhedron:seed=9002,scale=0.0383x0.0345x0.0343", (0.04097746142671802, -0.001798807657647208, -0.04916632733704018),
          (1.3331309691758648, 0.9357625735915495, -2.534823149129126))
#: The planner's #4 for the tuning set's polyhedron 9014: held at its least pull (~4.41 N), not at
#: 1.5x it, by the produced forces and by the dynamic check alike.
NARROW = ("polyhedron:seed=9014,scale=0.0421x0.0336x0.0419", (0.045721599808696396, 0.0052805378870207625, -0.04119756037379549),
          (1.3566252294795251, 0.23404058657769247, -1.1275041490511706))


@pytest.fixture(scope="module")
def kin():
    return HandKinematics()


def _evaluate(kin, text, position, rpy, settings=PRODUCED):
    obj = load_object(parse_object_string(text)).with_pose(pose_from_position_rpy(position, rpy))
    return evaluate_grasp(kin, obj, settings)


def _at(kin, ev, pull):
    return forces_at_pull(kin, ev.object, ev.angles, ev.result, ev.settings, pull)


@pytest.mark.parametrize("text, position, rpy", WEAK_ONLY, ids=["sphere", "polyhedron_7", "capsule"])
def test_the_reproducers_no_longer_hold(kin, text, position, rpy):
    weak = _evaluate(kin, text, position, rpy, THUMB_UP)
    assert weak.result.holds and weak.result.tension.total_N < 0.3  # what the weak verdict said
    ev = _evaluate(kin, text, position, rpy)
    verdict = ev.result.holding
    assert not ev.result.holds and ev.result.reason_code is SLIPS_AT_EVERY_PULL and ev.result.stability == "produced"
    assert ev.result.weak_reason_code.value == "ok" and ev.result.level == "ERROR"
    assert not verdict.holds and verdict.reason_code == SLIPS_AT_EVERY_PULL
    assert verdict.least_pull_N is None and "friction limit" in verdict.reason
    # and the dynamic check drops it at the wearer's maximum pull, through the same transmission
    _, sim = simulate_evaluation(kin, ev, 200.0, "whippletree")
    assert not sim.held


def test_a_grasp_the_produced_forces_hold_is_held_in_simulation_at_the_pull_it_reports(kin):
    ev = _evaluate(kin, *HELD)
    verdict = ev.result.holding
    assert verdict.holds and verdict.reason_code == "ok" and ev.result.holds
    # the wearer's pull is the verdict's cable tension; its per-finger tensions are the transmission's
    assert ev.result.cable_tension_N == pytest.approx(verdict.pull_N)
    assert 0.5 < verdict.least_pull_N < 5.0
    assert verdict.most_pull_N > verdict.least_pull_N
    assert verdict.pull_N == pytest.approx(1.5 * verdict.least_pull_N)  # the pull the wearer is told
    assert sum(verdict.tensions_N.values()) == pytest.approx(verdict.pull_N)  # equal shares of one pull
    assert len(set(round(t, 12) for t in verdict.tensions_N.values())) == 1
    pull, sim = simulate_evaluation(kin, ev)  # at the pull the verdict reports
    assert sim.held and pull == pytest.approx(verdict.pull_N)
    # unpulled, nothing squeezes it; at twice its least pull it still holds
    assert not _at(kin, ev, 0.0).holds
    assert _at(kin, ev, 2.0 * verdict.least_pull_N).holds


def test_near_links_are_the_links_a_few_millimetres_from_the_object(kin):
    ev = _evaluate(kin, "cylinder:radius=0.035,length=0.1", (0.045, 0.0, -0.06), (1.5708, 0.0, 0.0), THUMB_UP)
    touching = {c.link for c in ev.result.contacts}
    near = near_links(kin, ev.object, ev.angles, ev.result.contacts)
    assert near and all(0.0 <= gap <= 0.005 for _, gap in near)
    assert not touching & {c.link for c, _ in near}
    # the cup's thumb proximal link is 0.3 mm away where the thumb stopped on it
    assert dict((c.link, g) for c, g in near)["thumb_proximal"] == pytest.approx(3e-4, abs=2e-4)


def test_a_grasp_that_holds_only_near_its_least_pull_does_not_hold(kin):
    """Held at its least pull but not at the 1.5x a wearer is told: narrow_pull_range, and the
    dynamic check agrees at both pulls."""
    ev = _evaluate(kin, *NARROW)
    verdict = ev.result.holding
    assert not verdict.holds and verdict.reason_code == NARROW_PULL_RANGE
    assert verdict.least_pull_N == pytest.approx(4.41, abs=0.05)
    assert verdict.pull_N is None and "1.5x its least pull" in verdict.reason
    assert _at(kin, ev, verdict.least_pull_N).holds
    assert not _at(kin, ev, 1.5 * verdict.least_pull_N).holds
    assert simulate_evaluation(kin, ev, verdict.least_pull_N, "whippletree")[1].held
    assert not simulate_evaluation(kin, ev, 1.5 * verdict.least_pull_N, "whippletree")[1].held


def test_a_sliver_that_settles_beyond_the_models_range_holds_nowhere(kin):
    """The former sliver settles farther than the small-motion model vouches for at every pull:
    it holds nowhere, and the dynamic check drops it."""
    ev = _evaluate(kin, *SLIVER)
    verdict = ev.result.holding
    assert not verdict.holds and verdict.reason_code == SLIPS_AT_EVERY_PULL
    for pull in (1.22, 1.3):
        f = _at(kin, ev, pull)
        assert not f.holds and (f.displacement_m > SETTLE_LIMIT_M or f.rotation_rad > SETTLE_LIMIT_RAD)
        assert not simulate_evaluation(kin, ev, pull, "whippletree")[1].held


def test_a_produced_verdict_flattens_to_the_documented_fields(kin):
    from handgrasp_ros.grasp.finger_wrenches import result_wrenches
    from handgrasp_ros.grasp.result_row import result_fields

    ev = _evaluate(kin, *HELD)
    row = result_fields(ev.result)
    hv = ev.result.holding
    assert row["stability"] == "produced" and row["transmission"] == "whippletree"
    assert row["weak_reason_code"] == "ok" and row["holds"] is True
    assert row["cable_tension_N"] == pytest.approx(hv.pull_N) and row["least_pull_N"] == pytest.approx(hv.least_pull_N)
    # per finger: the transmission's equal shares of the pull, and the normal forces it produces
    assert all(row[f"cable_tension_{f}_N"] == pytest.approx(hv.pull_N / 5) for f in hv.shares)
    assert sum(v for k, v in row.items() if k.startswith("normal_force_")) > 0
    # the wrenches the hand applies balance gravity (m g along -y)
    net = sum(result_wrenches(ev.result, ev.object.centroid_palm).values())
    assert net[:3] == pytest.approx([0.0, 9.80665 * ev.object.mass, 0.0], abs=2e-3 * 9.80665 * ev.object.mass)
    weak = result_fields(_evaluate(kin, *HELD, settings=THUMB_UP).result)
    assert weak["stability"] == "weak" and "least_pull_N" not in weak


def test_the_json_carries_the_verdicts_forces(kin):
    d = _evaluate(kin, *HELD).to_dict()
    assert d["stability"] == "produced" and d["weak_reason_code"] == "ok"
    assert d["holding"]["pull_N"] == pytest.approx(d["cable_tension_N"])
    assert len(d["holding"]["forces_N"]) == len(d["holding"]["contacts"]) > len(d["contacts"]) - 1
    weak = _evaluate(kin, *HELD, settings=THUMB_UP).to_dict()
    assert weak["stability"] == "weak" and weak["holding"] is None
    # the least-tension forces behind the reported tension balance the weight
    total = np.sum(weak["tension"]["forces_N"], axis=0)
    np.testing.assert_allclose(total, -np.asarray(weak["w_ext"][:3]), atol=1e-6)


def test_the_produced_planner_finds_a_grasp_the_simulation_holds(kin):
    from handgrasp_ros.planning import plan_grasps

    obj = load_object(parse_object_string("polyhedron:seed=9006,scale=0.0242x0.0414x0.0455"))
    plan = plan_grasps(kin, obj, PRODUCED, budget=250)  # the default budget
    best = plan.best
    assert plan.holds and best.evaluation.result.stability == "produced" and best.evaluation.result.holds
    assert not any(c.demoted for c in plan.candidates)  # every kept candidate judged in full
    # the plan's verdict is evaluate's at the same pose, and the dynamic check holds it at its pull
    ev = evaluate_grasp(kin, obj.with_pose(best.pose), PRODUCED)
    assert ev.result.reason_code is best.evaluation.result.reason_code
    assert ev.result.cable_tension_N == pytest.approx(best.tension_N, rel=1e-9)
    assert best.tension_ratio == pytest.approx(best.tension_N / PRODUCED.limit_N)
    pull, sim = simulate_evaluation(kin, ev)
    assert sim.held and pull == pytest.approx(best.tension_N)


def test_a_produced_plan_that_holds_nothing_says_the_mechanism_holds_none_of_the_weak_holds(kin):
    """The README cup, thumb up: the weak verdict holds many presentations, the forces the hand
    produces through the whippletree none; the plan says so and quotes its best kept verdict."""
    from handgrasp_ros.planning import PlanOptions, plan_grasps

    cup = load_object(parse_object_string("cylinder:radius=0.035,length=0.1,mass=0.2"))
    plan = plan_grasps(kin, cup, PRODUCED, budget=60, options=PlanOptions(top=3, robust_top=0))
    assert not plan.holds and plan.reason_code == plan.best.evaluation.result.reason_code.value
    weak_holds = plan.verdicts.get("ok", 0) + plan.verdicts.get("tension_over_limit", 0)
    assert weak_holds > 0
    assert f"hold none of the poses tried: some cone forces balance the load in {weak_holds} of 60" in plan.reason
    assert plan.best.evaluation.result.reason in plan.reason


def test_when_no_kept_candidate_holds_a_second_batch_is_judged_in_full(kin, monkeypatch):
    """A tuning polyhedron (9603) whose 20 kept weak holds all fail the produced verdict (the
    search's one-pull probe passed none of its weak holds): the next 20 distinct weak holds, judged
    in full, hold one; without that second batch the plan holds nothing."""
    import handgrasp_ros.planning.planner as planner
    from handgrasp_ros.planning import PlanOptions, plan_grasps

    obj = load_object(parse_object_string("polyhedron:seed=9603,scale=0.0296x0.0281x0.0466"))
    options = PlanOptions(seed=0, robust_top=0)
    plan = plan_grasps(kin, obj, PRODUCED, 250, options)
    assert plan.holds and plan.best.evaluation.result.stability == "produced"
    assert len(plan.candidates) <= options.top and not any(c.demoted for c in plan.candidates)
    ev = evaluate_grasp(kin, obj.with_pose(plan.best.pose), PRODUCED)
    assert ev.result.holds and ev.result.cable_tension_N == pytest.approx(plan.best.tension_N, rel=1e-9)
    monkeypatch.setattr(planner, "PRODUCED_SECOND_BATCH", 0)
    assert not plan_grasps(kin, obj, PRODUCED, 250, options).holds
