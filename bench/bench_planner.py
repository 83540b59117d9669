"""Benchmark: the grasp planner (ours) vs uniform random presentations vs simulated annealing.

Side by side on the same objects, the same evaluation budget and the same settings (the demo's:
hand thumb up, gravity ``[0, -1, 0]`` in the palm frame, mu 0.5, fatigue-free limit 40 N):

* objects: the 100 seeded polyhedra of the first-contact benchmark (seeds 0-99, 16 points,
  half-extents 30 x 25 x 20 mm, density 1000 kg/m^3) and every YCB object in data/ycb;
* strategies (:func:`handgrasp_ros.planning.plan_grasps`, ``strategy=``): ``ours`` (geometric
  seeds from the principal axes + cross-entropy refinement), ``random`` (uniform centre of mass
  in the grasp region, uniform rotation), ``anneal`` (GraspIt!-style simulated annealing over
  the same 6-D pose, energy = the ranking key); all three share the evaluation, the push out of
  the palm and thumb, and the budget (default 250 evaluations, no robustness samples);
* figures per strategy: fraction of objects with a holding, in-limit grasp found; evaluations
  to the first holding grasp (median over the objects where it found one, and the mean with the
  budget + 1 for objects where it found none); best tension (median over objects every strategy
  held); plan time median (wall and CPU).

Then the demo objects (config/demo.yaml): a full plan each (top 20, hold probability of the top
5 with 25 samples each): plan time, and the planned best tension against the hand-tuned pose's.

The planner was developed on other objects (polyhedron seeds 2000-2099 and primitives of other
sizes), never tuned on these.

``python -m bench.bench_planner [--quick] [--budget N] [--json-out F]``; :func:`run` returns the figures.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
YCB = REPO / "data" / "ycb"  # shipped, CC BY 4.0
STRATEGIES = ("ours", "random", "anneal")


def _objects(n_polyhedra: int, n_ycb: int | None):
    from handgrasp_ros.objects import load_ycb, random_polyhedron

    objs = [random_polyhedron(seed, 16, (0.03, 0.025, 0.02), name=f"polyhedron_{seed}") for seed in range(n_polyhedra)]
    ycb = []
    if YCB.is_dir():
        folders = sorted(p for p in YCB.iterdir() if p.is_dir())
        for folder in folders[: n_ycb if n_ycb is not None else len(folders)]:
            ycb.append(load_ycb(folder))
    return objs, ycb


def _median(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return statistics.median(xs) if xs else math.nan


def compare(objs, budget: int, settings, log=None) -> dict:
    """Every strategy on every object: per-object rows and the summary per strategy."""
    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics.model import HandKinematics
    from handgrasp_ros.planning import PlanOptions, plan_grasps

    kin = HandKinematics(load_hand_config(None))
    rows = []
    for i, obj in enumerate(objs):
        row = {"object": obj.name}
        for st in STRATEGIES:
            p = plan_grasps(kin, obj, settings, budget, PlanOptions(strategy=st, robust_top=0, top=5, seed=i))
            row[st] = {"holds": p.holds, "first": p.first_hold_evaluation, "tension_N": p.best.tension_N if p.holds else None,
                       "time_s": p.time_s, "cpu_s": p.cpu_s, "reason_code": p.reason_code}
        rows.append(row)
        if log:
            log(f"{i + 1}/{len(objs)} {obj.name}: " + ", ".join(
                f"{st} {'holds' if row[st]['holds'] else row[st]['reason_code']} first {row[st]['first']} "
                f"T {row[st]['tension_N'] if row[st]['tension_N'] is None else round(row[st]['tension_N'], 2)}"
                for st in STRATEGIES))
    out = {"objects": len(objs), "budget": budget, "rows": rows}
    all_held = [r for r in rows if all(r[st]["holds"] for st in STRATEGIES)]
    for st in STRATEGIES:
        firsts = [r[st]["first"] for r in rows]
        out[st] = {
            "fraction_holding": sum(r[st]["holds"] for r in rows) / max(1, len(rows)),
            "first_hold_median": _median([f for f in firsts if f is not None]),
            "first_hold_mean_with_misses": statistics.mean([budget + 1 if f is None else f for f in firsts]) if rows else math.nan,
            "best_tension_median_N": _median([r[st]["tension_N"] for r in all_held]),
            "plan_time_median_s": _median([r[st]["time_s"] for r in rows]),
            "plan_cpu_median_s": _median([r[st]["cpu_s"] for r in rows]),
        }
    out["common_holding_objects"] = len(all_held)
    for st in ("random", "anneal"):
        a, b = out[st]["first_hold_mean_with_misses"], out["ours"]["first_hold_mean_with_misses"]
        out[f"first_hold_{st}_over_ours"] = a / b if b else math.nan
    return out


#: The demo objects with the poses tuned by hand before the planner (config/demo.yaml of 2026-12-15).
DEMO_TUNED = (
    ({"name": "cup", "shape": "cylinder", "radius": 0.035, "length": 0.10, "mass": 0.2}, (0.045, 0.0, -0.06), (math.pi / 2, 0, 0)),
    ({"name": "box", "shape": "box", "size": [0.05, 0.09, 0.05], "density": 1000.0}, (0.04, 0.0, -0.035), (0, 0, 0)),
    ({"name": "polyhedron_7", "shape": "polyhedron", "seed": 7, "scale": [0.03, 0.045, 0.03]}, (0.065, 0.0, -0.055), (0, 0, 0)),
    ({"name": "polyhedron_11", "shape": "polyhedron", "seed": 11, "scale": [0.03, 0.045, 0.03]}, (0.05, 0.0, -0.05), (0, 0, 0)),
    ({"name": "polyhedron_3", "shape": "polyhedron", "seed": 3, "scale": [0.03, 0.045, 0.03]}, (0.08, 0.0, -0.06), (0, 0, 0)),
    ({"name": "tennis_ball", "shape": "ycb", "mesh_path": "YcbTennisBall"}, (0.025, -0.0068, -0.072), (0, 0, 0)),
    ({"name": "soup_can", "shape": "ycb", "mesh_path": "YcbTomatoSoupCan"}, (0.0454, -0.0068, -0.0578), (math.pi / 2, 0, 0)),
)


def demo_plans(log=None) -> dict:
    """A full plan of each demo object; planned best tension vs the hand-tuned pose's."""
    from handgrasp_ros.evaluation import evaluate_grasp
    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics.model import HandKinematics
    from handgrasp_ros.objects.spec import load_object
    from handgrasp_ros.planning import PlanOptions, plan_grasps
    from handgrasp_ros.settings import GraspSettings

    settings = GraspSettings(gravity_direction=(0.0, -1.0, 0.0), mu=0.5, wearer_max_cable_force_N=200.0,
                             fatigue_free_fraction=0.2)
    kin = HandKinematics(load_hand_config(None))
    rows = []
    for spec, pos, rpy in DEMO_TUNED:
        spec = dict(spec, position=list(pos), orientation_rpy=list(rpy))
        if spec["shape"] == "ycb":
            if not (YCB / spec["mesh_path"]).is_dir():
                continue
            spec["mesh_path"] = str(YCB / spec["mesh_path"])
        obj = load_object(spec)
        r = evaluate_grasp(kin, obj, settings).result
        tuned = r.tension.total_N if r.holds else None
        p = plan_grasps(kin, obj, settings, 250, PlanOptions())
        rows.append({"object": obj.name, "holds": p.holds, "planned_tension_N": p.best.tension_N if p.holds else None,
                     "hold_probability": p.best.hold_probability, "tuned_tension_N": tuned,
                     "time_s": p.time_s, "cpu_s": p.cpu_s, "evaluations": p.evaluations + p.robust_evaluations})
        if log:
            log(f"demo {obj.name}: planned {rows[-1]['planned_tension_N']} N (P(hold) {p.best.hold_probability}) "
                f"vs tuned {tuned} N, {p.time_s:.2f} s wall, {p.cpu_s:.2f} s CPU")
    return {"rows": rows, "plan_time_median_s": _median([r["time_s"] for r in rows]),
            "plan_cpu_median_s": _median([r["cpu_s"] for r in rows]),
            "planned_le_tuned": sum(1 for r in rows if r["tuned_tension_N"] is not None and r["planned_tension_N"] is not None
                                    and r["planned_tension_N"] <= r["tuned_tension_N"]),
            "tuned_holding": sum(1 for r in rows if r["tuned_tension_N"] is not None)}


def run(quick: bool = False, budget: int = 250, log=None) -> dict:
    from handgrasp_ros.settings import GraspSettings

    settings = GraspSettings(gravity_direction=(0.0, -1.0, 0.0))
    load0 = os.getloadavg()[0]
    polys, ycb = _objects(20 if quick else 100, 4 if quick else None)
    out = {"load_start": load0, "polyhedra": compare(polys, budget, settings, log)}
    if ycb:
        out["ycb"] = compare(ycb, budget, settings, log)
    out["demo"] = demo_plans(log)
    out["load_end"] = os.getloadavg()[0]
    return out


def _summary(r: dict) -> str:
    lines = [f"load average {r['load_start']:.2f} -> {r['load_end']:.2f}"]
    for key in ("polyhedra", "ycb"):
        if key not in r:
            continue
        c = r[key]
        lines.append(f"{key}: {c['objects']} objects, budget {c['budget']} evaluations each")
        for st in STRATEGIES:
            s = c[st]
            lines.append(f"  {st:<7} holding in limit {100 * s['fraction_holding']:5.1f}%   first hold: median "
                         f"{s['first_hold_median']:.0f}, mean (misses = budget+1) {s['first_hold_mean_with_misses']:.1f}   "
                         f"best tension median {s['best_tension_median_N']:.3f} N (over {c['common_holding_objects']} "
                         f"objects all hold)   plan {s['plan_time_median_s']:.2f} s wall / {s['plan_cpu_median_s']:.2f} s CPU")
        lines.append(f"  evaluations to the first hold, random / ours {c['first_hold_random_over_ours']:.1f}, "
                     f"anneal / ours {c['first_hold_anneal_over_ours']:.1f}")
    d = r["demo"]
    lines.append(f"demo objects: full plan (top 20 + hold probability of the top 5 x 25) median "
                 f"{d['plan_time_median_s']:.2f} s wall, {d['plan_cpu_median_s']:.2f} s CPU; planned <= hand-tuned "
                 f"tension for {d['planned_le_tuned']} of {d['tuned_holding']} tuned poses that hold")
    for row in d["rows"]:
        lines.append(f"  {row['object']:<18} planned {row['planned_tension_N']} N P(hold) {row['hold_probability']} "
                     f"tuned {row['tuned_tension_N']} N  {row['time_s']:.2f} s")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="20 polyhedra and 4 YCB objects")
    ap.add_argument("--budget", type=int, default=250)
    ap.add_argument("--json-out", type=Path)
    a = ap.parse_args()
    r = run(a.quick, a.budget, log=lambda s: print(s, file=sys.stderr, flush=True))
    if a.json_out:
        a.json_out.write_text(json.dumps(r, indent=1, default=float))
    print(_summary(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
