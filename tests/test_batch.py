"""handgrasp_ros.batch: rows of a batch (1 or 2 processes) equal single evaluations."""

from __future__ import annotations

import csv
import math

import pytest

from handgrasp_ros.batch import COLUMNS, TIMING_COLUMNS, evaluate_jobs, polyhedron_jobs, row_from_evaluation, write_csv
from handgrasp_ros.evaluation import evaluate_grasp
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.spec import load_object
from handgrasp_ros.settings import GraspSettings

SETTINGS = GraspSettings(gravity_direction=(0.0, -1.0, 0.0))


def _same(a: dict, b: dict) -> None:
    for k in COLUMNS:
        if k in TIMING_COLUMNS:
            continue
        x, y = a[k], b[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        else:
            assert x == y, k


@pytest.fixture(scope="module")
def jobs():
    return polyhedron_jobs(2, seed0=7)


@pytest.fixture(scope="module")
def single(jobs):
    kin = HandKinematics()
    return [row_from_evaluation(evaluate_grasp(kin, load_object(s), SETTINGS), s, i) for i, s in enumerate(jobs)]


@pytest.mark.parametrize("processes", [1, 2])
def test_batch_rows_equal_single_evaluations(jobs, single, processes):
    rows = evaluate_jobs(jobs, SETTINGS, processes=processes)
    assert len(rows) == len(jobs) == 8
    for a, b in zip(rows, single):
        _same(a, b)
    assert {r["level"] for r in rows} <= {"OK", "WARN", "ERROR"}
    assert all(r["error"] == "" for r in rows)


def test_bad_spec_is_a_row_with_its_reason():
    rows = evaluate_jobs([{"shape": "sphere", "radius": -1.0}], SETTINGS, processes=1)
    assert rows[0]["level"] == "ERROR" and rows[0]["reason_code"] == "bad_input" and rows[0]["error"]


def test_csv_round_trip(tmp_path, single):
    path = write_csv(single, tmp_path / "b.csv")
    with open(path) as fh:
        back = list(csv.DictReader(fh))
    assert list(back[0]) == list(COLUMNS) and len(back) == len(single)
    assert back[0]["level"] == single[0]["level"] and float(back[0]["mass_kg"]) == single[0]["mass_kg"]


def test_workers_fork_from_one_thread_and_spawn_from_several():
    """The one start rule of batch and the study: a fresh one-thread process forks its pool; once it
    runs a second thread it spawns (and a pool started that way still evaluates)."""
    import subprocess
    import sys

    code = (
        "import threading\n"
        "from handgrasp_ros.workers import process_context\n"
        "print(process_context().get_start_method())\n"
        "stop = threading.Event(); t = threading.Thread(target=stop.wait); t.start()\n"
        "ctx = process_context()\n"
        "print(ctx.get_start_method())\n"
        "with ctx.Pool(1) as pool: print(pool.apply(sum, ([1, 2, 3],)))\n"
        "stop.set(); t.join()\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split() == ["fork", "spawn", "6"]
