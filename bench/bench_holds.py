"""Does "holds" mean holds? The suite's verdicts against the dynamic check, side by side.

``python -m bench.bench_holds [--quick] [--processes N] [--out out/bench_holds.json] [--grasps EARLIER.json]``

The grasps, from one seed base ``B`` (``--seed-base``; seeds of this benchmark only):

* the planner's top 5 (``handgrasp plan`` defaults, thumb up: gravity ``(0, -1, 0)``, planner seed
  ``B``; ``--planner-stability produced``: ranked on the produced-force verdict) for the 16 YCB objects of ``data/ycb`` and 30 seeded polyhedra (seeds ``B+1 .. B+30``,
  sizes drawn per seed);
* 100 random presentations of polyhedra (seeds ``B+101 .. B+125``, 4 poses each,
  ``random_polyhedron_jobs``).

``B = 9000`` is the **tuning set**: the produced-force verdict's pull margin was chosen on it.
``B = 9500`` is **held out**: the figures in BENCHMARKS.md come from it, run after the choice.

Each grasp is judged three ways, in the same run:

* ``weak`` (today's verdict): some cone forces balance gravity with cable tensions >= 0, each
  finger's tension free; simulated at its least-tension cable tensions when it holds;
* ``produced`` (the forces the mechanism produces, ``grasp.produced``) with the hand config's
  transmission (whippletree, equal shares): simulated at its least pull when it holds;
* every "cannot hold" (either) is simulated at the wearer's maximum pull (200 N, equal shares).

Printed: the confusion table per verdict and reason code, the share of "holds" held and of
"cannot hold" dropped (targets >= 95 % each), and the simulation's median wall time per grasp
on one core (target <= 0.3 s).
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

GRAVITY = (0.0, -1.0, 0.0)


def _grasp_set(quick: bool, base: int, planner_stability: str = "weak") -> list[dict]:
    """Object specs with poses: planner top 5 (YCB, polyhedra) and random presentations."""
    from handgrasp_ros.batch import random_polyhedron_jobs
    from handgrasp_ros.evaluation import GraspSettings
    from handgrasp_ros.kinematics.model import HandKinematics
    from handgrasp_ros.objects.spec import load_object, parse_object_string
    from handgrasp_ros.planning import plan_grasps
    from handgrasp_ros.resources import ycb_dir
    from handgrasp_ros.spatial import rpy_from_matrix

    kin = HandKinematics()
    settings = GraspSettings(gravity_direction=GRAVITY, stability=planner_stability)
    from handgrasp_ros.planning import PlanOptions

    rng = np.random.default_rng(base)
    objects = [f"ycb:{p.name}" for p in sorted(ycb_dir().iterdir()) if p.is_dir()]
    for seed in range(base + 1, base + 31):
        sx, sy, sz = rng.uniform(0.02, 0.05, 3)
        objects.append(f"polyhedron:seed={seed},scale={sx:.4f}x{sy:.4f}x{sz:.4f}")
    if quick:
        objects = objects[::6]
    grasps = []
    for k, text in enumerate(objects):
        obj = load_object(parse_object_string(text, ycb_root=ycb_dir()))
        plan = plan_grasps(kin, obj, settings, budget=250, options=PlanOptions(seed=base))
        for rank, c in enumerate(plan.candidates[:5]):
            grasps.append({"source": "plan", "object": text, "rank": rank + 1,
                           "position": [float(v) for v in c.pose[:3, 3]],
                           "rpy": [float(v) for v in rpy_from_matrix(c.pose[:3, :3])]})
        print(f"  planned {k + 1}/{len(objects)} {text}: {len(plan.candidates[:5])} candidates", file=sys.stderr)
    jobs = random_polyhedron_jobs(range(base + 101, base + 101 + (5 if quick else 25)), 4, rng_seed=base + 100)
    for j in jobs:
        sc = "x".join(f"{v:g}" for v in j["scale"])
        grasps.append({"source": "random", "object": f"polyhedron:seed={j['seed']},scale={sc}", "rank": None,
                       "position": j["position"], "rpy": j["orientation_rpy"]})
    return grasps


def _judge(g: dict) -> dict:
    """One grasp: the weak and the produced verdicts, each checked in simulation."""
    from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
    from handgrasp_ros.holding import produced_holding
    from handgrasp_ros.kinematics.model import HandKinematics
    from handgrasp_ros.objects.spec import load_object, parse_object_string, pose_from_position_rpy
    from handgrasp_ros.resources import ycb_dir
    from handgrasp_ros.simulation.grasp_check import simulate_evaluation

    kin = _judge.kin if hasattr(_judge, "kin") else HandKinematics()
    _judge.kin = kin
    settings = GraspSettings(gravity_direction=GRAVITY, stability="weak")
    obj = load_object(parse_object_string(g["object"], ycb_root=ycb_dir()))
    obj = obj.with_pose(pose_from_position_rpy(g["position"], g["rpy"]))
    ev = evaluate_grasp(kin, obj, settings)
    r = ev.result
    t0 = time.perf_counter()
    hold = produced_holding(kin, ev.object, ev.angles, r, settings.with_(stability="produced"))
    produced_s = time.perf_counter() - t0
    out = dict(g, weak_holds=bool(r.holds), weak_code=r.reason_code.value,
               weak_pull_N=float(r.tension.total_N) if r.tension is not None and r.tension.feasible else None,
               produced_holds=hold.holds, produced_code=hold.reason_code.value, least_pull_N=hold.least_pull_N,
               most_pull_N=hold.most_pull_N, pull_N=hold.pull_N, produced_s=produced_s, contacts=len(r.contacts))
    sims = {}
    if r.holds and out["weak_pull_N"] is not None:
        _, s = simulate_evaluation(kin, ev, transmission="independent")
        sims["weak_at_pull"] = s
    if hold.holds:
        _, s = simulate_evaluation(kin, ev, pull_N=hold.pull_N, transmission="whippletree")
        sims["produced_at_pull"] = s
    if not (r.holds and hold.holds):
        _, s = simulate_evaluation(kin, ev, pull_N=settings.wearer_max_cable_force_N, transmission="whippletree")
        sims["at_max_pull"] = s
    for key, s in sims.items():
        out[key] = {"held": s.held, "displacement_m": s.displacement_m, "rotation_rad": s.rotation_rad, "wall_s": s.wall_s}
    return out


def _table(rows: list[dict], verdict: str) -> dict:
    """Confusion counts of one verdict against the simulation."""
    holds_key = f"{verdict}_holds"
    at_pull = f"{verdict}_at_pull"
    t = {"holds": 0, "holds_held": 0, "cannot": 0, "cannot_dropped": 0, "by_code": {}}
    for r in rows:
        code = r[f"{verdict}_code"]
        c = t["by_code"].setdefault(code, {"n": 0, "held": 0})
        c["n"] += 1
        if r[holds_key]:
            t["holds"] += 1
            held = r[at_pull]["held"]
            t["holds_held"] += held
        else:
            t["cannot"] += 1
            held = r["at_max_pull"]["held"]
            t["cannot_dropped"] += not held
        c["held"] += held
    t["holds_held_fraction"] = t["holds_held"] / t["holds"] if t["holds"] else float("nan")
    t["cannot_dropped_fraction"] = t["cannot_dropped"] / t["cannot"] if t["cannot"] else float("nan")
    return t


GRASP_KEYS = ("source", "object", "rank", "position", "rpy")


def run(quick: bool = False, processes: int = 2, base: int = 9500, planner_stability: str = "weak",
        grasps: list[dict] | None = None) -> dict:
    t0 = time.perf_counter()
    if grasps is None:
        grasps = _grasp_set(quick, base, planner_stability)
    t_plan = time.perf_counter() - t0
    ctx = mp.get_context("fork")
    with ctx.Pool(processes) as pool:
        rows = []
        for k, row in enumerate(pool.imap(_judge, grasps, chunksize=2)):
            rows.append(row)
            if (k + 1) % 25 == 0:
                print(f"  judged {k + 1}/{len(grasps)}", file=sys.stderr)
    sim_times = [row[key]["wall_s"] for row in rows for key in ("weak_at_pull", "produced_at_pull", "at_max_pull") if key in row]
    return {
        "seed_base": base, "planner_stability": planner_stability, "grasps": len(rows), "plan_s": t_plan, "total_s": time.perf_counter() - t0,
        "weak": _table(rows, "weak"), "produced": _table(rows, "produced"),
        "sim_median_s": statistics.median(sim_times), "sim_runs": len(sim_times),
        "produced_median_ms": 1e3 * statistics.median(r["produced_s"] for r in rows),
        "rows": rows,
    }


def _print(res: dict) -> None:
    print(f"{res['grasps']} grasps ({res['sim_runs']} simulations, median {res['sim_median_s']:.3f} s each on one core; "
          f"produced-force verdict median {res['produced_median_ms']:.1f} ms)")
    for v in ("weak", "produced"):
        t = res[v]
        print(f"\n{v}: 'holds' held in simulation at its pull {t['holds_held']}/{t['holds']} "
              f"({100 * t['holds_held_fraction']:.0f} %); 'cannot hold' dropped at 200 N {t['cannot_dropped']}/{t['cannot']} "
              f"({100 * t['cannot_dropped_fraction']:.0f} %)")
        print(f"  {'reason code':<28} {'n':>4} {'held in sim':>12}")
        for code, c in sorted(t["by_code"].items()):
            print(f"  {code:<28} {c['n']:>4} {c['held']:>12}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--seed-base", type=int, default=9500, help="9500: held out (default); 9000: the tuning set")
    p.add_argument("--planner-stability", choices=("weak", "produced"), default="weak",
                   help="the verdict the planner ranks its top 5 on (default weak: the grasps the suite used to pick)")
    p.add_argument("--processes", type=int, default=2)
    p.add_argument("--out", type=Path, default=REPO / "out" / "bench_holds.json")
    p.add_argument("--grasps", type=Path, help="judge the grasps of an earlier result file again (no planning: "
                                               "a verdict's change, measured on the same grasps)")
    a = p.parse_args(argv)
    grasps = None
    if a.grasps is not None:
        earlier = json.loads(a.grasps.read_text())
        grasps = [{k: r[k] for k in GRASP_KEYS} for r in earlier["rows"]]
        a.seed_base, a.planner_stability = earlier["seed_base"], earlier["planner_stability"]
    res = run(a.quick, a.processes, a.seed_base, a.planner_stability, grasps)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=1, default=float))
    _print(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
