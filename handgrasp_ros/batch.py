"""Many grasps at once: :func:`evaluate_grasp` over objects x poses, on every core.

No rclpy. A job is a flat object spec of :func:`handgrasp_ros.objects.load_object` (pose
included); every job gives one flat row (:func:`row_from_evaluation`) with the verdict fields,
ready for CSV (:func:`write_csv`). Workers (``multiprocessing``) each build the hand model once;
rows come back in job order, so a batch run with any number of processes gives the same rows
as evaluating the jobs one by one (timing columns aside).

    from handgrasp_ros.batch import polyhedron_jobs, evaluate_jobs, write_csv
    rows = evaluate_jobs(polyhedron_jobs(1000), GraspSettings(gravity_direction=(0, -1, 0)), processes=2)
    write_csv(rows, "out/batch.csv")
"""

from __future__ import annotations

import csv
import math
import os
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from handgrasp_ros.evaluation import GraspEvaluation, evaluate_grasp
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.grasp import verdict
from handgrasp_ros.grasp.result_row import result_fields
from handgrasp_ros.grasp.verdict import ReasonCode
from handgrasp_ros.settings import DEFAULTS, GraspSettings
from handgrasp_ros.spatial import quat_from_xyzw, quat_to_matrix, rpy_from_matrix
from handgrasp_ros.workers import process_context

FINGERS = ("thumb", "index", "middle", "ring", "pinky")

#: Placements in the palm frame (m, rad) where the hand closes on a ~3-4.5 cm polyhedron
#: (those of config/demo.yaml), plus one turned 90 degrees about the palm x axis.
DEFAULT_POSES: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
    ((0.065, 0.0, -0.055), (0.0, 0.0, 0.0)),
    ((0.05, 0.0, -0.05), (0.0, 0.0, 0.0)),
    ((0.08, 0.0, -0.06), (0.0, 0.0, 0.0)),
    ((0.065, 0.0, -0.055), (math.pi / 2, 0.0, 0.0)),
)

#: Columns of a row, in order (per-finger columns for thumb..pinky).
COLUMNS: tuple[str, ...] = (
    "job", "object", "kind", "seed", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "mass_kg",
    "level", "holds", "reason_code", "reason", "cone_decided", "solver", "pyramid_reason_code", "equilibrium", "force_closure", "force_closure_margin",
    "epsilon", "num_contacts", "sigma_min", "cable_tension_N", "cable_tension_ratio", "stability", "least_pull_N",
    *(f"s_contact_{f}" for f in FINGERS), *(f"normal_force_{f}_N" for f in FINGERS), "palm_contact",
    "error", "time_ms", "forces_ms", "exact_cone_ms",
)
#: Columns that depend on the machine, not on the grasp (forces_ms: the equilibrium and
#: least-tension solves; exact_cone_ms: the part of it confirming a pyramid answer on the exact cone).
TIMING_COLUMNS = ("time_ms", "forces_ms", "exact_cone_ms")


def polyhedron_jobs(n: int, poses: Sequence = DEFAULT_POSES, seed0: int = 0, n_points: int = 12,
                    scale: Sequence[float] = (0.03, 0.045, 0.03), density: float = 1000.0) -> list[dict[str, Any]]:
    """``n`` seeded random polyhedra (seeds ``seed0 ..``) x ``poses``: object specs, seed-major."""
    jobs = []
    for seed in range(seed0, seed0 + n):
        for pos, rpy in poses:
            jobs.append({"shape": "polyhedron", "seed": seed, "n_points": n_points, "scale": [float(v) for v in scale],
                         "density": density, "position": [float(v) for v in pos],
                         "orientation_rpy": [float(v) for v in rpy], "name": f"polyhedron_{seed}"})
    return jobs


def random_polyhedron_jobs(seeds: Sequence[int], per_seed: int, rng_seed: int = 0, n_points: int = 12,
                           scale: Sequence[float] = (0.03, 0.045, 0.03), density: float = 1000.0,
                           centre: Sequence[float] = (0.065, 0.0, -0.055),
                           half_range: Sequence[float] = (0.02, 0.02, 0.015)) -> list[dict[str, Any]]:
    """Seeded polyhedra in random presentations: ``per_seed`` poses per seed, reproducible from ``rng_seed``.

    Per seed, a quarter of the poses each are nearly degenerate in one of three ways, the
    rest uniform: (1) uniform: position uniform in ``centre +- half_range`` (palm frame, m),
    orientation uniform on SO(3) (rpy of a uniform unit quaternion); (2) axis-aligned:
    roll, pitch, yaw multiples of pi/2 (symmetric, rank-deficient contact sets); (3) a
    uniform pose moved to the far end of the range (grazing first contacts); (4) a copy of
    the previous pose moved by ~1e-9 m / rad (nearly identical problems one after another).
    """
    import numpy as np

    rng = np.random.default_rng(rng_seed)
    c = np.asarray(centre, dtype=float)
    h = np.asarray(half_range, dtype=float)

    def uniform_rpy():
        x, y, z, w = (float(v) for v in rng.normal(size=4))  # normalised by quat_from_xyzw
        return list(rpy_from_matrix(quat_to_matrix(quat_from_xyzw(x, y, z, w))))

    jobs: list[dict[str, Any]] = []
    for seed in seeds:
        prev = None
        for i in range(per_seed):
            kind = i % 4
            if kind == 1:
                pos = c + rng.uniform(-1, 1, 3) * h
                rpy = [float(v) for v in rng.integers(-2, 3, 3) * (math.pi / 2)]
            elif kind == 2:
                pos = c + np.sign(rng.uniform(-1, 1, 3)) * h * rng.uniform(0.9, 1.0, 3)
                rpy = uniform_rpy()
            elif kind == 3 and prev is not None:
                pos = np.asarray(prev[0]) + rng.normal(size=3) * 1e-9
                rpy = [float(v) for v in np.asarray(prev[1]) + rng.normal(size=3) * 1e-9]
            else:
                pos = c + rng.uniform(-1, 1, 3) * h
                rpy = uniform_rpy()
            prev = ([float(v) for v in pos], [float(v) for v in rpy])
            jobs.append({"shape": "polyhedron", "seed": int(seed), "n_points": n_points,
                         "scale": [float(v) for v in scale], "density": density, "position": prev[0],
                         "orientation_rpy": prev[1], "name": f"polyhedron_{seed}"})
    return jobs


#: Batch columns read from :func:`~handgrasp_ros.grasp.result_row.result_fields` under their
#: own name (``num_contacts`` is its ``contacts``; ``cable_tension_N`` its
#: ``required_cable_tension_N``: a batch judges a pose also over the limit).
_RESULT_COLUMNS: tuple[str, ...] = (
    "level", "holds", "reason_code", "reason", "cone_decided", "solver", "pyramid_reason_code", "equilibrium",
    "force_closure", "force_closure_margin", "epsilon", "sigma_min", "cable_tension_ratio", "palm_contact", "stability",
)


def row_from_evaluation(ev: GraspEvaluation, spec: Mapping[str, Any], job: int = 0) -> dict[str, Any]:
    """One flat row: the object, its pose, and the verdict fields of the evaluation
    (:func:`~handgrasp_ros.grasp.result_row.result_fields`; NaN stays NaN, a finger without
    contact has normal force 0.0)."""
    r = ev.result
    fields = result_fields(r)
    row = _spec_columns(spec, job)
    row.update({"object": ev.object.name, "kind": ev.object.kind, "mass_kg": float(ev.object.mass)})
    row.update({c: fields[c] for c in _RESULT_COLUMNS})
    row.update({
        "num_contacts": fields["contacts"], "cable_tension_N": fields["required_cable_tension_N"],
        "least_pull_N": fields.get("least_pull_N", math.nan),
        "error": "", "time_ms": 1e3 * float(ev.timings_s.get("total", 0.0)),
        "forces_ms": 1e3 * float(r.timings_s.get("equilibrium", 0.0) + r.timings_s.get("tension", 0.0)),
        "exact_cone_ms": 1e3 * float(r.timings_s.get("exact_confirmation", 0.0)),
    })
    for f in FINGERS:
        fr = ev.closure.results.get(f)
        row[f"s_contact_{f}"] = float("nan") if fr is None or fr.s_contact is None else float(fr.s_contact)
        row[f"normal_force_{f}_N"] = fields.get(f"normal_force_{f}_N", 0.0)
    return row


def _spec_columns(spec: Mapping[str, Any], job: int) -> dict[str, Any]:
    pos = list(spec.get("position", (0.0, 0.0, 0.0)))
    rpy = list(spec.get("orientation_rpy", (0.0, 0.0, 0.0)))
    row: dict[str, Any] = {c: "" for c in COLUMNS}
    row.update({"job": job, "object": spec.get("name", spec.get("shape", "")), "kind": spec.get("shape", ""),
                "seed": spec.get("seed", ""), "x_m": pos[0], "y_m": pos[1], "z_m": pos[2],
                "roll_rad": rpy[0], "pitch_rad": rpy[1], "yaw_rad": rpy[2]})
    return row


# ------------------------------------------------------------------------------ workers
_KIN = None
_SETTINGS: GraspSettings | None = None
_BASE_DIR: Path | None = None


def _init_worker(hand_config: str | None, settings: GraspSettings, base_dir: str | None) -> None:
    global _KIN, _SETTINGS, _BASE_DIR
    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics.model import HandKinematics

    _KIN = HandKinematics(load_hand_config(hand_config))
    _SETTINGS = settings
    _BASE_DIR = Path(base_dir) if base_dir else None


def _evaluate_one(item: tuple[int, Mapping[str, Any]]) -> dict[str, Any]:
    from handgrasp_ros.objects.spec import load_object

    job, spec = item
    t0 = time.perf_counter()
    try:
        obj = load_object(spec, base_dir=_BASE_DIR)
        return row_from_evaluation(evaluate_grasp(_KIN, obj, _SETTINGS), spec, job)
    except HandgraspError as e:  # a bad spec is a row with its reason, not the end of the batch
        row = _spec_columns(spec, job)
        row.update({"level": verdict.ERROR, "holds": False, "reason_code": ReasonCode.BAD_INPUT.value,
                    "error": str(e), "time_ms": 1e3 * (time.perf_counter() - t0)})
        return row


def evaluate_jobs(jobs: Iterable[Mapping[str, Any]], settings: GraspSettings = DEFAULTS, processes: int | None = None,
                  hand_config: str | Path | None = None, base_dir: str | Path | None = None,
                  chunksize: int | None = None) -> list[dict[str, Any]]:
    """Evaluate every job (object spec) with ``settings``; one row per job, in job order.

    ``processes``: worker processes (None = every core, 1 = in this process, no pool).
    """
    items = list(enumerate(jobs))
    processes = os.cpu_count() or 1 if processes is None else int(processes)
    args = (None if hand_config is None else str(hand_config), settings, None if base_dir is None else str(base_dir))
    if processes <= 1 or len(items) <= 1:
        _init_worker(*args)
        return [_evaluate_one(it) for it in items]
    ctx = process_context()
    chunksize = chunksize or max(1, min(32, len(items) // (4 * processes)))
    with ctx.Pool(processes, initializer=_init_worker, initargs=args) as pool:
        return list(pool.imap(_evaluate_one, items, chunksize=chunksize))


def write_csv(rows: Sequence[Mapping[str, Any]], path: str | Path) -> Path:
    """Rows to a CSV file (header = :data:`COLUMNS`); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    return path
