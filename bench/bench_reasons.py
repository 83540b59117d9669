"""Verdict reasons over many random presentations: reason codes, solver failures, deciding solver and cone.

Jobs: :func:`handgrasp_ros.batch.random_polyhedron_jobs` on held-out polyhedron seeds (default
2000-2249, 40 presentations each = 10,000; a quarter each axis-aligned, grazing, or a 1e-9 copy
of the previous pose), gravity [0, -1, 0], mu 0.5, hard finger, 8 facets, ``cone=pyramid`` (every
"cannot hold" / "over the limit" confirmed on the exact cone), evaluated with
``evaluate_jobs(..., processes=2)``. Reports the count of each reason code, of ``solver_failure``
(target 0), which solver decided (nnls / osqp / clarabel) and which cone (pyramid / exact), and
the cost of the extra solves: the forces stage's time (equilibrium + least tension) split into the
fast path and the exact-cone confirmations, per row and in total, against the batch's wall time.

``python -m bench.bench_reasons [--seeds N] [--per-seed K] [--processes P] [--json-out F]``
(default 250 x 40 = 10,000 presentations on 2 processes: ~2-3 min on a quiet 2-core machine).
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

from handgrasp_ros.batch import evaluate_jobs, random_polyhedron_jobs  # noqa: E402
from handgrasp_ros.settings import GraspSettings  # noqa: E402

SETTINGS = GraspSettings(gravity_direction=(0.0, -1.0, 0.0))
SEED0 = 2000


def run(seeds: int = 250, per_seed: int = 40, processes: int = 2, settings: GraspSettings = SETTINGS) -> dict:
    jobs = random_polyhedron_jobs(range(SEED0, SEED0 + seeds), per_seed, rng_seed=13)
    t0 = time.perf_counter()
    rows = evaluate_jobs(jobs, settings, processes=processes)
    wall = time.perf_counter() - t0
    ok_rows = [r for r in rows if not r["error"]]
    forces = sum(float(r["forces_ms"]) for r in ok_rows)
    exact = sum(float(r["exact_cone_ms"]) for r in ok_rows)
    confirmed = [r for r in ok_rows if float(r["exact_cone_ms"]) > 0.0]
    total = sum(float(r["time_ms"]) for r in ok_rows)
    failures = [r for r in rows if r["reason_code"] == "solver_failure"]
    return {
        "presentations": len(jobs), "seeds": f"{SEED0}-{SEED0 + seeds - 1}", "per_seed": per_seed,
        "processes": processes, "cores": os.cpu_count(), "load_1min": os.getloadavg()[0],
        "wall_s": wall, "grasps_per_s": len(jobs) / wall,
        "reasons": dict(Counter(r["reason_code"] for r in rows).most_common()),
        "solver_failures": len(failures),
        "solver_failure_specs": [{k: r[k] for k in ("seed", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "reason")}
                                 for r in failures[:10]],
        "decided_by_solver": dict(Counter(r["solver"] for r in ok_rows).most_common()),
        "decided_by_cone": dict(Counter(r["cone_decided"] for r in ok_rows).most_common()),
        "exact_confirmations": len(confirmed),
        "exact_decided": sum(1 for r in confirmed if r["cone_decided"] == "exact"),
        "verdicts_changed_by_exact_cone": dict(Counter(f"{r['pyramid_reason_code']} -> {r['reason_code']}" for r in ok_rows
                                                       if r["pyramid_reason_code"] not in ("", r["reason_code"]))),
        "evaluation_ms_total": total,
        "forces_ms_total": forces,
        "exact_cone_ms_total": exact,
        "exact_cone_ms_per_confirmed_row": exact / max(1, len(confirmed)),
        "exact_cone_share_of_evaluation": exact / total if total else 0.0,
        "fast_forces_ms_per_row": (forces - exact) / max(1, len(ok_rows)),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=250)
    p.add_argument("--per-seed", type=int, default=40)
    p.add_argument("--processes", type=int, default=2)
    p.add_argument("--cone", choices=("pyramid", "exact"), default="pyramid")
    p.add_argument("--json-out", type=Path)
    a = p.parse_args(argv)
    r = run(a.seeds, a.per_seed, a.processes, SETTINGS.with_(cone=a.cone))
    text = json.dumps(r, indent=1)
    print(text)
    if a.json_out:
        a.json_out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
