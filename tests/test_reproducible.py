"""A grasp's row never depends on what was evaluated before it (issue 19).

Held-out polyhedron seeds 700-759 (the benchmarks use 0-999 in seed order with the fixed
poses, the issue's 500-529; these are random presentations of their own, a quarter of
them nearly degenerate: axis-aligned, grazing, or a 1e-9 copy of the previous pose),
evaluated in one order, shuffled, and each in a fresh process: identical rows, every
column but the timings. And the issue's reproducer: the same verdict twice in one
process, in the batch and in ``handgrasp evaluate``.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import subprocess
import sys

import numpy as np
import pytest

from handgrasp_ros import batch
from handgrasp_ros.batch import TIMING_COLUMNS, evaluate_jobs, random_polyhedron_jobs
from handgrasp_ros.settings import GraspSettings

#: The weak verdict: the solver path of issue 19 (its fallbacks, the exact-cone confirmation).
SETTINGS = GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="weak")
#: The issue's job (seed 522 in a random presentation): solver_failure, then gravity_not_resistible.
REPRO = {"shape": "polyhedron", "seed": 522, "n_points": 12, "scale": [0.03, 0.045, 0.03], "density": 1000.0,
         "position": [0.0685768788519401, 0.004499650669431601, -0.06163666132400876],
         "orientation_rpy": [-0.380654929727136, 2.666012428989718, 2.036155153932441], "name": "p522"}


def _key(row: dict) -> tuple:
    return tuple((k, "nan" if isinstance(v, float) and math.isnan(v) else v)
                 for k, v in row.items() if k not in TIMING_COLUMNS and k != "job")


def _fresh(item):
    """One job in a process that has evaluated nothing before (forkserver child, one task)."""
    batch._init_worker(None, SETTINGS, None)
    return batch._evaluate_one(item)


@pytest.fixture(scope="module")
def jobs():
    return random_polyhedron_jobs(range(700, 760), 5, rng_seed=19) + [REPRO]


@pytest.fixture(scope="module")
def in_order(jobs):
    return evaluate_jobs(jobs, SETTINGS, processes=1)


def test_jobs_include_failing_and_fallback_cases(in_order):
    codes = {r["reason_code"] for r in in_order}
    # the set is not trivial: grasps that hold, that cannot hold and over the limit
    assert {"ok", "gravity_not_resistible", "tension_over_limit"} <= codes
    assert any(r["cone_decided"] == "exact" for r in in_order)
    assert not any(r["reason_code"] == "solver_failure" for r in in_order)


def test_shuffled_order_gives_identical_rows(jobs, in_order):
    perm = np.random.default_rng(5).permutation(len(jobs))
    shuffled = evaluate_jobs([jobs[i] for i in perm], SETTINGS, processes=1)
    # twice in a row, too: every job evaluated right after itself
    doubled = evaluate_jobs([j for j in jobs[:40] for _ in (0, 1)], SETTINGS, processes=1)
    for j, i in enumerate(perm):
        assert _key(shuffled[j]) == _key(in_order[i]), jobs[i]
    for j in range(40):
        assert _key(doubled[2 * j]) == _key(doubled[2 * j + 1]) == _key(in_order[j]), jobs[j]


def test_each_job_in_a_fresh_process_gives_identical_rows(jobs, in_order):
    ctx = mp.get_context("forkserver")
    # imports only (no evaluation state): the children fork from a server that has evaluated nothing
    ctx.set_forkserver_preload(["handgrasp_ros.batch", "handgrasp_ros.evaluation", "handgrasp_ros.contacts.search",
                                "handgrasp_ros.objects.spec", "coal", "clarabel", "osqp"])
    with ctx.Pool(2, maxtasksperchild=1) as pool:
        fresh = pool.map(_fresh, list(enumerate(jobs)), chunksize=1)
    for a, b, job in zip(fresh, in_order, jobs):
        assert _key(a) == _key(b), job


def test_reproducer_same_verdict_in_batch_twice_and_in_the_cli():
    rows = evaluate_jobs([REPRO, REPRO], SETTINGS, processes=1)
    assert _key(rows[0]) == _key(rows[1])
    assert rows[0]["reason_code"] != "solver_failure"
    cmd = [sys.executable, "-m", "handgrasp_ros.cli.evaluate", "polyhedron:seed=522,n_points=12,scale=0.03x0.045x0.03",
           "--position", *map(str, REPRO["position"]), "--rpy", *map(str, REPRO["orientation_rpy"]),
           "--gravity", "0", "-1", "0", "--stability", "weak", "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=120)
    d = json.loads(out.stdout)
    assert (d["reason_code"], d["cone_decided"], d["solver"]) == (rows[0]["reason_code"], rows[0]["cone_decided"],
                                                                  rows[0]["solver"])
    assert d["tension"]["total_N"] == pytest.approx(rows[0]["cable_tension_N"], rel=1e-12)
