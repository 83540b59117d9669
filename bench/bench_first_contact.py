"""Benchmark: first contact of all 5 fingers, ours (certified conservative advancement) vs Hwang 2025's grid.

Same 100 random polyhedra (seeds 0..99, 16 points, half-extents 30 x 25 x 20 mm, centre at
[0.08, 0, -0.045] m in the palm frame, in front of and under the fingers). Ours: any_link mode,
capsule links, collision scene built once per object (not timed), exact to 1e-5 m. ``*_evals`` count distance evaluations per hand
(5 fingers): unlike the times, they do not depend on the machine's load. Grid: Hwang 2025's
test along the cam path at theta_1 step 0.02 rad (vectorised numpy, line fingertip). Plus ours on
a ~1000-face YCB collision mesh (data/ycb): the pear (one non-convex part of
1006 faces), its model origin at [0.08, 0, -0.10] m, under the open hand, so that all five fingers
close and touch it (``ycb_fingers_touching``); before 2026-12-13 it sat at [0.09, 0, -0.045],
where four fingers overlapped it at s = 0 and the figure timed mostly those overlap checks.

Ours runs compiled (``contacts/_geometry.c``: the same certified search with GJK / triangle
distances, and the compiled nearest-surface lookup); ``python_*`` is the same search in Python
(``FirstContactSolver.compiled = False``, the surface lookup in Python too), timed side by side on
the same objects.

Then a sphere, a capsule and a cylinder (``sphere_*``, ``capsule_*``, ``cylinder_*``), searched on
the analytic solids (closed-form distances; GJK on the cylinder's support function).

``python -m bench.bench_first_contact`` prints the figures; :func:`run` returns them.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from bench.study_grid_contact import grid_first_contact
from handgrasp_ros.contacts import FirstContactSolver
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.objects import load_ycb, pose_from_position_rpy, random_polyhedron

DATA = Path(__file__).resolve().parents[1] / "data"  # the shipped YCB meshes (CC BY 4.0)


def _median_time(fn, repeat: int = 5) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


class _PythonSearch:
    """The Python search and surface lookup, for the side-by-side figure."""

    def __init__(self, solver: FirstContactSolver) -> None:
        self.solver = solver

    def close_hand(self, obj):
        from handgrasp_ros.contacts import surface

        saved, surface._geometry = surface._geometry, None
        self.solver.compiled = False
        try:
            return self.solver.close_hand(obj)
        finally:
            surface._geometry = saved
            self.solver.compiled = True


def _primitives() -> dict:
    """A sphere, a capsule and a cylinder (axis along the palm's y) in front of and under the
    fingers, where every finger but the thumb closes on them."""
    from handgrasp_ros.objects import capsule, cylinder, sphere

    across = pose_from_position_rpy([0.08, 0.0, -0.05], [1.5708, 0.0, 0.0])
    return {"sphere": sphere(0.03, pose=pose_from_position_rpy([0.08, 0.0, -0.05])),
            "capsule": capsule(0.02, 0.06, pose=across), "cylinder": cylinder(0.025, 0.08, pose=across)}


def run(n_objects: int = 100) -> dict:
    kin = HandKinematics()
    solver = FirstContactSolver(kin)
    python = _PythonSearch(solver)
    fingers = kin.config.finger_names
    ours, py, grid, faces, touching, evals = [], [], [], [], 0, []
    for seed in range(n_objects):
        obj = random_polyhedron(seed, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045))
        faces.append(len(obj.collision_parts[0].faces))
        solver.scene(obj)  # build the collision objects once (cached)
        hc = solver.close_hand(obj)
        touching += sum(r.s_contact is not None for r in hc.results.values())
        evals.append(sum(r.evaluations for r in hc.results.values()))
        ours.append(_median_time(lambda obj=obj: solver.close_hand(obj)))
        py.append(_median_time(lambda obj=obj: python.close_hand(obj)))
        grid.append(_median_time(lambda obj=obj: [grid_first_contact(kin, obj, f, 0.02) for f in fingers], repeat=3))
    out = {
        "objects": n_objects,
        "faces_median": float(np.median(faces)),
        "fingers_touching_per_object": touching / n_objects,
        "ours_median_ms": 1e3 * float(np.median(ours)),
        "python_median_ms": 1e3 * float(np.median(py)),
        "python_over_ours": float(np.median(py) / np.median(ours)),
        "ours_evals_per_hand": float(np.mean(evals)),
        "grid_median_ms": 1e3 * float(np.median(grid)),
        "grid_over_ours": float(np.median(grid) / np.median(ours)),
    }
    # analytic primitives (issue 13: the solid, not its tessellation), under the open hand
    for name, obj in _primitives().items():
        solver.scene(obj)
        hc = solver.close_hand(obj)
        out[f"{name}_fingers_touching"] = sum(r.s_contact is not None for r in hc.results.values())
        out[f"{name}_ours_median_ms"] = 1e3 * _median_time(lambda obj=obj: solver.close_hand(obj), repeat=21)
        out[f"{name}_python_median_ms"] = 1e3 * _median_time(lambda obj=obj: python.close_hand(obj), repeat=11)
    ycb = DATA / "ycb" / "YcbPear"
    if ycb.is_dir():
        pear = load_ycb(ycb, pose=pose_from_position_rpy([0.08, 0.0, -0.10]))
        solver.scene(pear)
        hc = solver.close_hand(pear)
        out["ycb"] = "YcbPear"
        out["ycb_faces"] = sum(len(p.faces) for p in pear.collision_parts)
        out["ycb_fingers_touching"] = sum(r.s_contact is not None for r in hc.results.values())
        out["ycb_ours_evals"] = sum(r.evaluations for r in hc.results.values())
        out["ycb_ours_median_ms"] = 1e3 * _median_time(lambda: solver.close_hand(pear), repeat=21)
        out["ycb_python_median_ms"] = 1e3 * _median_time(lambda: python.close_hand(pear), repeat=21)
        out["ycb_grid_median_ms"] = 1e3 * _median_time(
            lambda: [grid_first_contact(kin, pear, f, 0.02) for f in fingers], repeat=5)
    return out


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k:32s} {v:.4g}" if isinstance(v, float) else f"{k:32s} {v}")
