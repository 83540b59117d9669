"""Full grasp evaluation (``evaluate_grasp``: close 5 fingers, contacts, G, QP, epsilon, tension),
and the same without epsilon (the issue's figure: close + contacts + G + QP + closure + tension).

The objects of config/demo.yaml (the YCB ones from data/ycb), its gravity
[0, -1, 0] and mu; each evaluated ``repeat`` times with epsilon (when force closure), then
``repeat`` times without, after one warm-up of each (the first call builds the object's
collision scene). Until 2026-12-13 the two settings alternated call by call, which charged each
no-epsilon call the cache misses of the qhull call before it (~0.2-0.4 ms, measured). Figures per object: median total / close / analyse time, ms; and the
median over the objects.

``python -m bench.bench_evaluate``; :func:`run` returns a dict.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from handgrasp_ros.evaluation import evaluate_grasp  # noqa: E402
from handgrasp_ros.kinematics import HandKinematics  # noqa: E402
from handgrasp_ros.objects.spec import load_object  # noqa: E402
from handgrasp_ros.settings import GraspSettings  # noqa: E402

YCB = REPO / "data" / "ycb"  # shipped, CC BY 4.0


def run(repeat: int = 20) -> dict:
    demo = yaml.safe_load((REPO / "config" / "demo.yaml").read_text())
    settings = GraspSettings(gravity_direction=tuple(demo["gravity_direction"]), mu=demo["mu"],
                             wearer_max_cable_force_N=demo["wearer_max_cable_force_N"],
                             fatigue_free_fraction=demo["fatigue_free_fraction"])
    no_epsilon = settings.with_(compute_epsilon=False)
    kin = HandKinematics()
    out: dict = {"objects": {}}
    from bench.bench_planner import DEMO_TUNED

    tuned = {s["name"]: (list(p), list(r)) for s, p, r in DEMO_TUNED}
    for spec in demo["objects"]:
        spec = dict(spec)
        if "position" not in spec:  # planned by the demo: time the pose tuned by hand before the planner
            spec["position"], spec["orientation_rpy"] = tuned[spec["name"]]
        if spec.pop("ycb", False):
            if not YCB.is_dir():
                continue
            spec["mesh_path"] = str(YCB / spec["mesh_path"])
        obj = load_object(spec)
        ev = evaluate_grasp(kin, obj, settings)
        evaluate_grasp(kin, obj, no_epsilon)
        ts = {"total": [], "close": [], "analyse": [], "total_no_epsilon": []}
        for _ in range(repeat):
            e = evaluate_grasp(kin, obj, settings)
            for k in ("total", "close", "analyse"):
                ts[k].append(e.timings_s[k])
        for _ in range(repeat):
            ts["total_no_epsilon"].append(evaluate_grasp(kin, obj, no_epsilon).timings_s["total"])
        out["objects"][spec["name"]] = {f"{k}_ms": 1e3 * float(np.median(v)) for k, v in ts.items()} | {
            "level": ev.result.level, "contacts": len(ev.result.contacts)}
    totals = [o["total_ms"] for o in out["objects"].values()]
    out["median_total_ms"] = float(np.median(totals))
    out["median_close_ms"] = float(np.median([o["close_ms"] for o in out["objects"].values()]))
    out["median_analyse_ms"] = float(np.median([o["analyse_ms"] for o in out["objects"].values()]))
    out["median_total_no_epsilon_ms"] = float(np.median([o["total_no_epsilon_ms"] for o in out["objects"].values()]))
    return out


if __name__ == "__main__":
    r = run()
    for name, o in r["objects"].items():
        print(f"{name:<16} {o['level']:<6} {o['contacts']:>2} contacts  total {o['total_ms']:7.2f} ms "
              f"(close {o['close_ms']:.2f}, analyse {o['analyse_ms']:.2f})")
    print(f"median over objects: {r['median_total_ms']:.2f} ms (epsilon when force closure), "
          f"{r['median_total_no_epsilon_ms']:.2f} ms without epsilon")
