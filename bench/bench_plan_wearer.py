"""Can a wearer trust the planner's #1? Today's planner against the one ranked for the wearer, side by side.

``python -m bench.bench_plan_wearer [--quick] [--seeds 2] [--processes 2] [--reference 2000] [--out out/bench_plan_wearer.json]``

Objects the planner was never tuned on (seeds of this benchmark only): 20 polyhedra (seeds
9801-9820, sizes drawn per seed in [0.02, 0.05] m), 6 primitives and the 16 YCB objects of
``data/ycb``; each with the hand thumb up (gravity ``(0, -1, 0)``) and palm down (``(0, 0, -1)``),
planner seeds ``0 .. seeds-1``. Two planners, each on every (object, gravity, seed), budget 250:

* ``today``: ``stability weak``, ``rank tension`` (the least tension first, in 0.4 N bins);
* ``wearer``: ``stability produced``, ``rank wearer`` (the defaults of this release but for the
  stability: the forces the hand produces, robust above P 0.9, then the safe pull).

Per plan: does the #1 hold in the dynamic check (MuJoCo, :mod:`handgrasp_ros.simulation`) at the
pull the plan reports (``today``: its least-tension tensions; ``wearer``: the told pull through the
whippletree); its reported hold probability against 100 fresh samples (seed 777777, drawn
independently of the planner's), the bias being reported minus fresh; whether the seeds agree on
found / not found; CPU s per plan by object kind. Where a plan finds nothing, a random search of
``--reference`` presentations with the same verdict (uniform positions in the grasp region, uniform
rotations: the planner's random baseline, same verdict) looks for a hold the plan missed.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

GRAVITIES = {"thumb_up": (0.0, -1.0, 0.0), "palm_down": (0.0, 0.0, -1.0)}
PRIMITIVES = ["sphere:radius=0.03", "sphere:radius=0.042,mass=0.15", "capsule:radius=0.02,length=0.06",
              "capsule:radius=0.022,length=0.05", "cylinder:radius=0.035,length=0.1,mass=0.2", "box:size=0.05x0.09x0.05"]
ARMS = {"today": {"stability": "weak", "rank": "tension"}, "wearer": {"stability": "produced", "rank": "wearer"}}
FRESH_SEED = 777_777
FRESH_SAMPLES = 100


def objects(quick: bool) -> list[str]:
    from handgrasp_ros.resources import ycb_dir

    rng = np.random.default_rng(9800)
    polys = []
    for seed in range(9801, 9821):
        sx, sy, sz = rng.uniform(0.02, 0.05, 3)
        polys.append(f"polyhedron:seed={seed},scale={sx:.4f}x{sy:.4f}x{sz:.4f}")
    ycb = [f"ycb:{p.name}" for p in sorted(ycb_dir().iterdir()) if p.is_dir()]
    out = polys + PRIMITIVES + ycb
    return out[::7] if quick else out


def kind_of(text: str) -> str:
    return "ycb" if text.startswith("ycb:") else text.split(":")[0]


def _load(text: str):
    from handgrasp_ros.objects.spec import load_object, parse_object_string
    from handgrasp_ros.resources import ycb_dir

    spec = parse_object_string(text, ycb_root=ycb_dir())
    return load_object(spec)


def plan_one(task: tuple) -> dict:
    """One plan, its #1 checked: in simulation at its reported pull, and with 100 fresh samples."""
    text, gname, seed, arm, reference = task
    from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
    from handgrasp_ros.kinematics.model import HandKinematics
    from handgrasp_ros.planning import PlanOptions, hold_probability, plan_grasps
    from handgrasp_ros.simulation.grasp_check import simulate_evaluation

    kin = plan_one.kin if hasattr(plan_one, "kin") else HandKinematics()
    plan_one.kin = kin
    a = ARMS[arm]
    settings = GraspSettings(gravity_direction=GRAVITIES[gname], stability=a["stability"])
    obj = _load(text)
    c0 = time.process_time()
    plan = plan_grasps(kin, obj, settings, 250, PlanOptions(seed=seed, rank=a["rank"]))
    cpu = time.process_time() - c0
    row = {"object": text, "kind": kind_of(text), "gravity": gname, "seed": seed, "arm": arm, "cpu_s": cpu,
           "holds": plan.holds, "reason_code": plan.reason_code}
    best = plan.best
    if plan.holds:
        ev = evaluate_grasp(kin, obj.with_pose(best.pose), settings)
        pull, sim = simulate_evaluation(kin, ev, transmission="independent" if a["stability"] == "weak" else None)
        fresh = hold_probability(kin, obj, best, settings, FRESH_SAMPLES, seed=FRESH_SEED)
        row.update(pull_N=best.tension_N, sim_pull_N=pull, sim_held=sim.held, sim_displacement_m=sim.displacement_m,
                   reported_p=best.hold_probability, reported_ci95=best.hold_probability_ci95,
                   selection_p=best.selection_probability, fresh_p=fresh.probability,
                   position=[float(v) for v in best.pose[:3, 3]])
    elif reference:
        row["reference"] = random_reference(kin, obj, settings, reference, seed)
    return row


def random_reference(kin, obj, settings, n: int, seed: int) -> dict:
    """The planner's random baseline (``strategy random``: uniform positions in the grasp region,
    uniform rotations, the same verdict, push-out and final judgement) with ``n`` evaluations."""
    from handgrasp_ros.planning import PlanOptions, plan_grasps

    ref = plan_grasps(kin, obj, settings, n, PlanOptions(strategy="random", seed=10_000 + seed, robust_top=0, rank="tension"))
    return {"samples": n, "holds": ref.holds, "best_N": ref.best.tension_N if ref.holds else None}


def summarise(rows: list[dict]) -> dict:
    out = {}
    for arm in ARMS:
        rs = [r for r in rows if r["arm"] == arm]
        held = [r for r in rs if r["holds"]]
        bias = [r["reported_p"] - r["fresh_p"] for r in held if r.get("reported_p") is not None]
        by_key: dict = {}
        for r in rs:
            by_key.setdefault((r["object"], r["gravity"]), set()).add(r["holds"])
        misses = [r for r in rs if not r["holds"] and r.get("reference", {}).get("best_N") is not None
                  and r["reference"]["best_N"] <= 40.0]
        cpu = {}
        for k in sorted({r["kind"] for r in rs}):
            cpu[k] = statistics.median(r["cpu_s"] for r in rs if r["kind"] == k)
        out[arm] = {
            "plans": len(rs), "found": len(held),
            "sim_held_of_found": sum(r["sim_held"] for r in held),
            "sim_held_fraction": sum(r["sim_held"] for r in held) / len(held) if held else float("nan"),
            "median_reported_p": statistics.median(r["reported_p"] for r in held if r.get("reported_p") is not None) if held else None,
            "median_fresh_p": statistics.median(r["fresh_p"] for r in held) if held else None,
            "mean_bias": statistics.fmean(bias) if bias else None,
            "seed_agreement": sum(len(v) == 1 for v in by_key.values()) / len(by_key) if by_key else float("nan"),
            "misses": len(misses), "reference_runs": sum(1 for r in rs if "reference" in r),
            "median_cpu_s_by_kind": cpu,
        }
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--processes", type=int, default=2)
    p.add_argument("--reference", type=int, default=2000, help="random presentations per plan that found nothing (0: none)")
    p.add_argument("--out", type=Path, default=REPO / "out" / "bench_plan_wearer.json")
    a = p.parse_args(argv)
    tasks = [(o, g, s, arm, a.reference) for o in objects(a.quick) for g in GRAVITIES for s in range(a.seeds) for arm in ARMS]
    t0 = time.perf_counter()
    rows = []
    with mp.get_context("fork").Pool(a.processes) as pool:
        for k, row in enumerate(pool.imap_unordered(plan_one, tasks)):
            rows.append(row)
            if (k + 1) % 10 == 0:
                print(f"  {k + 1}/{len(tasks)} plans ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    res = {"tasks": len(tasks), "wall_s": time.perf_counter() - t0, "summary": summarise(rows), "rows": rows}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=1, default=float))
    for arm, s in res["summary"].items():
        print(f"{arm}: #1 found {s['found']}/{s['plans']}; held in simulation at its reported pull "
              f"{s['sim_held_of_found']}/{s['found']} ({100 * s['sim_held_fraction']:.0f} %); median #1 P reported "
              f"{s['median_reported_p']} vs fresh {s['median_fresh_p']} (mean bias {s['mean_bias']}); seed agreement "
              f"{100 * s['seed_agreement']:.0f} %; misses {s['misses']} of {s['reference_runs']} checked")
        print("  median CPU s per plan: " + ", ".join(f"{k} {v:.2f}" for k, v in s["median_cpu_s_by_kind"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
