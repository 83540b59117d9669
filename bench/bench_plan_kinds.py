"""Benchmark: CPU per plan by object kind (polyhedra, primitives, YCB meshes, a large mesh).

One default plan per object (``handgrasp plan``'s defaults: budget 250, top 20, hold
probability of the top 5 x 25; hand thumb up, gravity ``[0, -1, 0]`` in the palm frame), its
CPU time (``GraspPlan.cpu_s``: this process, the plan alone, imports and hand model excluded):

* polyhedra: seeds 0-2 (16 points, half-extents 30 x 25 x 20 mm);
* primitives: the sphere r 42 mm and the capsule r 22 mm, l 60 mm (0.15 kg each), the cup
  cylinder r 35 mm, l 100 mm (0.2 kg), the box 50 x 90 x 50 mm;
* YCB: the tennis ball (624 triangles), the pear (1,006), the medium clamp (33 parts);
* a large mesh: a 20,000-triangle torus (R 30 mm, r 12 mm, 0.1 kg), as a ``/grasp/object``
  mesh arrives (``from_arrays``).

Each tree given (``--before PATH``: another checkout, e.g. the main branch; this checkout is
always "after") plans every object in a fresh process of its own with ``PYTHONPATH`` at that
tree, so both run the same script side by side in one run; the plans' results (every field
but times) are compared object by object, and the fields that differ are named. Targets (issue 28): <= 1 s CPU for every kind,
sphere and capsule <= 1.5x the median polyhedron.

``python -m bench.bench_plan_kinds [--before PATH] [--json-out F]``; :func:`run` returns the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: (kind, label, object string or None for the large mesh, extra settings)
OBJECTS = (
    ("polyhedron", "polyhedron 0", "polyhedron:seed=0", {}),
    ("polyhedron", "polyhedron 1", "polyhedron:seed=1", {}),
    ("polyhedron", "polyhedron 2", "polyhedron:seed=2", {}),
    ("sphere", "sphere r 0.042", "sphere:radius=0.042", {"mass": 0.15}),
    ("capsule", "capsule r 0.022 l 0.06", "capsule:radius=0.022,length=0.06", {"mass": 0.15}),
    ("cylinder", "cylinder r 0.035 l 0.1", "cylinder:radius=0.035,length=0.1", {"mass": 0.2}),
    ("box", "box 0.05x0.09x0.05", "box:size=0.05x0.09x0.05", {}),
    ("ycb", "YcbTennisBall", "ycb:YcbTennisBall", {}),
    ("ycb", "YcbPear", "ycb:YcbPear", {}),
    ("ycb", "YcbMediumClamp", "ycb:YcbMediumClamp", {}),
    ("large mesh", "torus, 20,000 triangles", None, {}),
)


def _worker() -> int:
    """Plan every object with the handgrasp_ros on PYTHONPATH; one JSON line per object."""
    import trimesh

    from handgrasp_ros.evaluation import GraspSettings
    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics.model import HandKinematics
    from handgrasp_ros.objects.mesh_file import from_arrays
    from handgrasp_ros.objects.spec import load_object, parse_object_string
    from handgrasp_ros.planning import PlanOptions, plan_grasps

    kin = HandKinematics(load_hand_config(None))
    settings = GraspSettings(gravity_direction=(0.0, -1.0, 0.0))
    for kind, label, text, extra in OBJECTS:
        if text is None:
            m = trimesh.creation.torus(0.03, 0.012, major_sections=200, minor_sections=50)
            obj = from_arrays(m.vertices, m.faces, mass=0.1, name="torus")
        else:
            obj = load_object({**parse_object_string(text, ycb_root=None), **extra})
        faces = sum(len(p.faces) for p in obj.collision_parts)
        plan = plan_grasps(kin, obj, settings, 250, PlanOptions())
        d = plan.to_dict()
        for k in ("time_s", "cpu_s", "stopped", "proxy"):
            d.pop(k, None)
        print(json.dumps({"kind": kind, "object": label, "triangles": faces, "cpu_s": plan.cpu_s,
                          "wall_s": plan.time_s, "holds": plan.holds,
                          "best_N": plan.best.tension_N if plan.holds else None,
                          "proxy": getattr(plan, "proxy", None), "result": d}, default=float), flush=True)
    return 0


def _plan_tree(tree: Path, log=None) -> list[dict]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker"], env=env, cwd=str(tree),
                          capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        raise RuntimeError(f"worker on {tree} failed: {proc.stderr[-2000:]}")
    rows = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    if log:
        log(f"{tree}: {len(rows)} plans in {time.monotonic() - t0:.0f} s")
    return rows


def _medians(rows: list[dict]) -> dict:
    by: dict[str, list[float]] = {}
    for r in rows:
        by.setdefault(r["kind"], []).append(r["cpu_s"])
    return {k: statistics.median(v) for k, v in by.items()}


def run(before: Path | None = None, log=None) -> dict:
    load0 = os.getloadavg()[0]
    trees = {"after": REPO} | ({"before": Path(before).resolve()} if before is not None else {})
    out: dict = {"load_start": load0, "trees": {k: str(v) for k, v in trees.items()}}
    for name in ("before", "after"):  # before first: the slower tree does not run on a cooled machine
        if name in trees:
            rows = _plan_tree(trees[name], log)
            poly = _medians(rows)["polyhedron"]
            out[name] = {"rows": rows, "median_cpu_s": _medians(rows),
                         "sphere_over_polyhedron": next(r["cpu_s"] for r in rows if r["kind"] == "sphere") / poly,
                         "capsule_over_polyhedron": next(r["cpu_s"] for r in rows if r["kind"] == "capsule") / poly}
    if "before" in out:  # per object, the result fields that differ ([]: the same plan)
        out["differences"] = {a["object"]: sorted(k for k in a["result"].keys() | b["result"].keys()
                                                  if a["result"].get(k) != b["result"].get(k))
                              for a, b in zip(out["before"]["rows"], out["after"]["rows"])}
    out["load_end"] = os.getloadavg()[0]
    return out


def _summary(r: dict) -> str:
    lines = [f"load average {r['load_start']:.2f} -> {r['load_end']:.2f}; CPU per default plan (s)"]
    names = [n for n in ("before", "after") if n in r]
    lines.append(f"{'object':<26} {'kind':<11} {'triangles':>9} " + " ".join(f"{n:>8}" for n in names)
                 + ("  result" if "differences" in r else ""))
    for i, row in enumerate(r["after"]["rows"]):
        cells = " ".join(f"{r[n]['rows'][i]['cpu_s']:8.2f}" for n in names)
        same = ""
        if "differences" in r:
            diff = r["differences"][row["object"]]
            same = "  same" if not diff else "  differs: " + ", ".join(diff) + (" (proxy)" if row["proxy"] else "")
        lines.append(f"{row['object']:<26} {row['kind']:<11} {row['triangles']:>9} {cells}{same}")
    for kind in r["after"]["median_cpu_s"]:
        lines.append(f"median {kind:<19} {'':<11} {'':>9} " + " ".join(f"{r[n]['median_cpu_s'][kind]:8.2f}" for n in names))
    for q in ("sphere_over_polyhedron", "capsule_over_polyhedron"):
        lines.append(f"{q.replace('_', ' '):<48} " + " ".join(f"{r[n][q]:7.2f}x" for n in names))
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", type=Path, help="another checkout to plan the same objects with (e.g. main)")
    ap.add_argument("--json-out", type=Path)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        return _worker()
    r = run(a.before, log=lambda s: print(s, file=sys.stderr, flush=True))
    if a.json_out:
        a.json_out.write_text(json.dumps(r, indent=1, default=float))
    print(_summary(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
