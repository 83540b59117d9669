"""Batch scale: ``handgrasp_ros.batch`` over seeded polyhedra x poses, 1 and 2 processes.

Jobs: seeded random polyhedra (12 points, half-extents 30 x 45 x 30 mm, as config/demo.yaml) x
the 4 built-in poses (:data:`handgrasp_ros.batch.DEFAULT_POSES`), gravity [0, -1, 0], mu 0.5,
hard finger, epsilon when force closure. The same jobs run with 1 process (no pool) and with 2
(multiprocessing, fork); grasps/s = jobs / wall time including the pool's start. Then the whole
set (``n_full`` polyhedra x 4) runs on every core and is written as CSV to out/ (one row per grasp,
verdict fields); the rows of the 2-process run are checked equal to the 1-process ones.

``python -m bench.bench_batch [--quick]``; :func:`run` returns a dict.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from handgrasp_ros.batch import COLUMNS, TIMING_COLUMNS, evaluate_jobs, polyhedron_jobs, write_csv  # noqa: E402
from handgrasp_ros.settings import GraspSettings  # noqa: E402

SETTINGS = GraspSettings(gravity_direction=(0.0, -1.0, 0.0))


def _same_rows(a, b) -> bool:
    def norm(r):
        return tuple("nan" if isinstance(v, float) and v != v else v for k, v in r.items() if k not in TIMING_COLUMNS)
    return all(norm(x) == norm(y) for x, y in zip(a, b)) and len(a) == len(b)


def run(quick: bool = False, n_scaling: int | None = None, n_full: int | None = None,
        csv_path: Path = REPO / "out" / "bench_batch_rows.csv") -> dict:
    n_scaling = n_scaling or (40 if quick else 150)
    n_full = n_full or (100 if quick else 1000)
    jobs = polyhedron_jobs(n_scaling)
    from handgrasp_ros.workers import process_context

    out: dict = {"cores": os.cpu_count(), "scaling_jobs": len(jobs),
                 "start_method": process_context().get_start_method()}
    rows = {}
    for p in (1, 2):
        t0 = time.perf_counter()
        rows[p] = evaluate_jobs(jobs, SETTINGS, processes=p)
        dt = time.perf_counter() - t0
        out[f"grasps_per_s_{p}proc"] = len(jobs) / dt
    out["speedup_2_over_1"] = out["grasps_per_s_2proc"] / out["grasps_per_s_1proc"]
    out["rows_equal_1_vs_2"] = _same_rows(rows[1], rows[2])
    per = sorted(r["time_ms"] for r in rows[1])
    out["grasp_ms_median_1proc"] = per[len(per) // 2]
    full = polyhedron_jobs(n_full)
    t0 = time.perf_counter()
    full_rows = evaluate_jobs(full, SETTINGS, processes=None)
    dt = time.perf_counter() - t0
    write_csv(full_rows, csv_path)
    out.update({"full_jobs": len(full), "full_polyhedra": n_full, "full_seconds": dt,
                "grasps_per_s_all_cores": len(full) / dt, "csv": str(csv_path.relative_to(REPO) if csv_path.is_relative_to(REPO) else csv_path),
                "csv_columns": len(COLUMNS),
                "levels": dict(Counter(r["level"] for r in full_rows)),
                "reasons": dict(Counter(r["reason_code"] for r in full_rows))})
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json-out", type=Path, help="also write the result dict to this file")
    a = ap.parse_args()
    res = run(quick=a.quick)
    if a.json_out:
        a.json_out.write_text(json.dumps(res))
    print(json.dumps(res, indent=1))
