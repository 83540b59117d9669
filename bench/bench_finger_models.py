"""The finger as printed against Hwang 2025's cam: coupled vs tendon fingers, side by side.

``python -m bench.bench_finger_models [--grasps bench/results_holds.json] [--limit N] [--plan-ycb]
[--processes 2] [--out out/bench_finger_models.json]``

The same presentations are closed and judged twice in one run, with the hand config's
``finger_model: coupled`` (one fold per finger, the cam; a finger stops whole at its first
contact) and ``finger_model: tendon`` (a tendon over every joint; the links beyond the first that
touches keep curling). Each is judged by the forces the hand produces (``stability: produced``,
whippletree, thumb up, mu 0.5) and checked in the dynamic check of the same model (MuJoCo: the
joint coupling, or the tendon with joint springs): a "holds" at the pull it tells the wearer, a
"cannot hold" at the wearer's maximum (200 N). Reported per model: contacts per grasp, holds,
and agreement with the dynamic check ("holds" held, "cannot hold" dropped).

The presentations are those of an earlier ``bench_holds`` run (``--grasps``, default the rows of
``bench/results_holds.json``: held-out seeds 9700, the planner's top 5 for the 16 YCB objects and
30 polyhedra, and 100 random presentations), never used to tune either model.

``--plan-ycb`` also plans every YCB object with each model (``plan_grasps``, budget 250, planner
seed 9700, ``stability: produced``) and counts the objects with an in-limit hold, the same budget
and seed for both.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

GRAVITY = (0.0, -1.0, 0.0)
MODELS = ("coupled", "tendon")
GRASP_KEYS = ("source", "object", "rank", "position", "rpy")


def _hand_file(model: str, folder: Path) -> Path:
    from handgrasp_ros.resources import default_hand_config

    data = yaml.safe_load(default_hand_config().read_text())
    data["finger_model"] = model
    p = folder / f"hand_{model}.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


_KIN: dict = {}


def _kin(model: str, folder: str):
    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics.model import HandKinematics

    if model not in _KIN:
        _KIN[model] = HandKinematics(load_hand_config(_hand_file(model, Path(folder))))
    return _KIN[model]


def _judge(job: tuple[dict, str]) -> dict:
    """One presentation, both models: contacts, the produced verdict, the dynamic check."""
    from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
    from handgrasp_ros.objects.spec import load_object, parse_object_string, pose_from_position_rpy
    from handgrasp_ros.resources import ycb_dir
    from handgrasp_ros.simulation.grasp_check import simulate_evaluation

    g, folder = job
    settings = GraspSettings(gravity_direction=GRAVITY, stability="produced")
    obj = load_object(parse_object_string(g["object"], ycb_root=ycb_dir()))
    obj = obj.with_pose(pose_from_position_rpy(g["position"], g["rpy"]))
    out = {k: g[k] for k in GRASP_KEYS}
    for model in MODELS:
        kin = _kin(model, folder)
        t0 = time.perf_counter()
        ev = evaluate_grasp(kin, obj, settings)
        judge_s = time.perf_counter() - t0
        r = ev.result
        pull = r.holding.pull_N if r.holds else settings.wearer_max_cable_force_N
        _, sim = simulate_evaluation(kin, ev, pull_N=pull, transmission="whippletree")
        links = {c.link for c in r.contacts}
        out[model] = {"contacts": len(r.contacts), "links": len(links), "holds": bool(r.holds),
                      "code": r.reason_code.value, "pull_N": pull, "held": bool(sim.held),
                      "agrees": bool(sim.held) == bool(r.holds), "judge_s": judge_s, "sim_s": sim.wall_s}
    return out


def _plan(job: tuple[str, str, str]) -> dict:
    from handgrasp_ros.evaluation import GraspSettings
    from handgrasp_ros.objects.spec import load_object, parse_object_string
    from handgrasp_ros.planning import PlanOptions, plan_grasps
    from handgrasp_ros.resources import ycb_dir

    text, model, folder = job
    kin = _kin(model, folder)
    obj = load_object(parse_object_string(text, ycb_root=ycb_dir()))
    t0 = time.perf_counter()
    plan = plan_grasps(kin, obj, GraspSettings(gravity_direction=GRAVITY, stability="produced"), budget=250,
                       options=PlanOptions(seed=9700))
    best = plan.candidates[0] if plan.candidates else None
    return {"object": text, "model": model, "holds": bool(plan.holds), "s": time.perf_counter() - t0,
            "contacts": len(best.evaluation.result.contacts) if best is not None and best.evaluation is not None else 0}


def _summary(rows: list[dict]) -> dict:
    out = {}
    for model in MODELS:
        m = [r[model] for r in rows]
        holds = [x for x in m if x["holds"]]
        cannot = [x for x in m if not x["holds"]]
        out[model] = {
            "grasps": len(m),
            "contacts_mean": statistics.fmean(x["contacts"] for x in m),
            "contacts_median": statistics.median(x["contacts"] for x in m),
            "links_mean": statistics.fmean(x["links"] for x in m),
            "holds": len(holds), "holds_held": sum(x["held"] for x in holds),
            "cannot": len(cannot), "cannot_dropped": sum(not x["held"] for x in cannot),
            "agreement": sum(x["agrees"] for x in m) / len(m),
            "held_in_sim": sum(x["held"] for x in m),
            "judge_median_ms": 1e3 * statistics.median(x["judge_s"] for x in m),
        }
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", default=str(REPO / "bench" / "results_holds.json"))
    ap.add_argument("--limit", type=int, default=0, help="judge only the first N presentations (0: all)")
    ap.add_argument("--plan-ycb", action="store_true")
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--out", default=str(REPO / "out" / "bench_finger_models.json"))
    a = ap.parse_args(argv)
    grasps = [{k: r[k] for k in GRASP_KEYS} for r in json.loads(Path(a.grasps).read_text())["rows"]]
    if a.limit:
        grasps = grasps[:a.limit]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        with mp.get_context("fork").Pool(a.processes) as pool:
            rows = []
            for k, row in enumerate(pool.imap(_judge, [(g, folder) for g in grasps], chunksize=2)):
                rows.append(row)
                if (k + 1) % 25 == 0:
                    print(f"  judged {k + 1}/{len(grasps)}", file=sys.stderr)
            plans = []
            if a.plan_ycb:
                from handgrasp_ros.resources import ycb_dir

                objects = [f"ycb:{p.name}" for p in sorted(ycb_dir().iterdir()) if p.is_dir()]
                plans = pool.map(_plan, [(o, m, folder) for o in objects for m in MODELS], chunksize=1)
    res = {"grasps_from": a.grasps, "total_s": time.perf_counter() - t0, "summary": _summary(rows),
           "by_source": {src: _summary([r for r in rows if r["source"] == src])
                         for src in sorted({r["source"] for r in rows})}, "rows": rows}
    if plans:
        res["plan_ycb"] = {m: {"objects": sum(p["model"] == m for p in plans),
                               "held_in_limit": sum(p["holds"] for p in plans if p["model"] == m),
                               "contacts_of_first_median": statistics.median(p["contacts"] for p in plans if p["model"] == m),
                               "plan_s_median": statistics.median(p["s"] for p in plans if p["model"] == m)}
                           for m in MODELS}
        res["plans"] = plans
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=1))
    print(f"{len(rows)} presentations, {res['total_s']:.0f} s")
    print(f"{'model':<8} {'contacts':>9} {'links':>6} {'holds':>6} {'held':>5} {'cannot':>7} {'dropped':>8} {'agree':>6} "
          f"{'judge ms':>9}")
    for m, s in res["summary"].items():
        print(f"{m:<8} {s['contacts_mean']:>9.2f} {s['links_mean']:>6.2f} {s['holds']:>6} {s['holds_held']:>5} "
              f"{s['cannot']:>7} {s['cannot_dropped']:>8} {100 * s['agreement']:>5.0f}% {s['judge_median_ms']:>9.1f}")
    for src, summ in res["by_source"].items():
        print(f"  {src}: " + "; ".join(f"{m} contacts {x['contacts_mean']:.2f}, holds {x['holds']} (held {x['holds_held']}), "
                                       f"agree {100 * x['agreement']:.0f} %" for m, x in summ.items()))
    for m, s in res.get("plan_ycb", {}).items():
        print(f"plan {m}: {s['held_in_limit']}/{s['objects']} YCB objects held in limit; #1 contacts median "
              f"{s['contacts_of_first_median']}; plan median {s['plan_s_median']:.1f} s")
    print(f"rows: {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
