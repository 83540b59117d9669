"""Hand variants and the design study (handgrasp_ros.hand.variants, handgrasp_ros.study, handgrasp study).

A small study (2 variants x 3 small objects, a tiny budget) is run once in this process (the
reference rows); the other engines, a killed-and-resumed CLI run and the card are compared with it.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from handgrasp_ros.cli.study import main as study_main
from handgrasp_ros.evaluation import evaluate_grasp
from handgrasp_ros.exceptions import ConfigError, StudyError
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.hand.variants import load_variants, parse_variants
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.spec import load_object
from handgrasp_ros.planning import PlanOptions
from handgrasp_ros.settings import GraspSettings
from handgrasp_ros.study import COLUMN_NAMES, make_tasks, pair_seed, read_rows, run_study

REPO = Path(__file__).resolve().parents[1]
BASE = REPO / "config" / "raptor_hand.yaml"
OBJECTS = ["polyhedron:seed=3", "cylinder:radius=0.02,length=0.08", "box:size=0.03x0.05x0.03"]
VARIANTS = {"base": {"mu": 0.3}, "big_rubber": {"scale": 1.2, "mu": 0.8}}
# the CLI's defaults with --top 3 --robust-top 1 --robust-samples 5 --budget 30
SETTINGS = GraspSettings(gravity_direction=(0.0, -1.0, 0.0))
WEAK = SETTINGS.with_(stability="weak")  # the closed form of T_i = tau_s / (dx/ds) is the weak verdict's least tension
OPTIONS = PlanOptions(top=3, robust_top=1, robust_samples=5)
BUDGET = 30
CLI_ARGS = ["--budget", str(BUDGET), "--top", "3", "--robust-top", "1", "--robust-samples", "5", "--no-figure",
            "--no-progress"]


def _variants_file(tmp: Path, variants: dict | None = None) -> Path:
    p = tmp / "variants.yaml"
    p.write_text(yaml.safe_dump({"base": str(BASE), "variants": variants or VARIANTS}))
    return p


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("study")


@pytest.fixture(scope="module")
def tasks(study_dir):
    return make_tasks(load_variants(_variants_file(study_dir)), OBJECTS, SETTINGS, BUDGET, OPTIONS)


@pytest.fixture(scope="module")
def reference(study_dir, tasks):
    """The study run in this process: (result, rows table)."""
    r = run_study(tasks, study_dir / "one", processes=1, progress=False)
    return r, read_rows(r.paths["dataset"])


# ----------------------------------------------------------------------------- variants
def _planar_tips(config, angles) -> np.ndarray:
    """Fingertips from the config alone (no URDF, no Pinocchio): each finger is a planar chain in
    its frame, seg_end = seg_start + L_k (cos th_k, 0, -sin th_k) with cumulative angles th_k
    (Hwang 2025), placed by its base pose."""
    tips, i = [], 0
    for f in config.fingers:
        th = np.cumsum(angles[i:i + f.n_joints])
        i += f.n_joints
        local = sum(L * np.array([math.cos(t), 0.0, -math.sin(t)]) for L, t in zip(f.link_lengths, th))
        tips.append(np.asarray(f.base_xyz) + f.base_rotation() @ local)
    return np.array(tips)


def test_scale_1_2_scales_the_fingertips_by_1_2(tmp_path):
    (v,) = load_variants(_variants_file(tmp_path, {"big": {"scale": 1.2}}))
    base = load_hand_config(BASE)
    kin = HandKinematics(v.config)
    assert "<robot name=\"raptor_hand_big\">" in v.urdf()
    for s in (0.0, 0.3, 0.7, 1.0):
        q = kin.angles_from_folds(s)
        tips = kin.fingertip_positions(q)  # Pinocchio on the variant's generated URDF
        np.testing.assert_allclose(tips, 1.2 * _planar_tips(base, q), atol=1e-12)
    assert np.linalg.norm(tips[1] - tips[0]) > 0.01  # a closed hand, not a degenerate one
    assert v.config.palm_mass == pytest.approx(base.palm_mass * 1.2**3, rel=1e-12)
    assert v.config.wrist_lever_arm == pytest.approx(1.2 * base.wrist_lever_arm, rel=1e-12)


def test_full_fold_excursion_trades_wrist_range_for_pull(tmp_path):
    """T_i = tau_s / (dx/ds): 1.3x the cable per fold -> the same grasp needs 1/1.3 the tension,
    and 1.3x the wrist flexion for the same fold."""
    base_v, long_v = load_variants(_variants_file(tmp_path, {"b": {}, "long": {"full_fold_excursion": 0.026}}))
    assert long_v.config.fingers[1].cable_excursion == pytest.approx(0.026)
    obj = load_object({"shape": "cylinder", "radius": 0.035, "length": 0.1, "mass": 0.2,
                       "position": [0.045, 0.0, -0.06], "orientation_rpy": [1.5708, 0.0, 0.0]})
    kb, kl = HandKinematics(base_v.config), HandKinematics(long_v.config)
    eb, el = evaluate_grasp(kb, obj, WEAK), evaluate_grasp(kl, obj, WEAK)
    assert eb.result.holds and el.result.holds
    tb, tl = eb.result.tension, el.result.tension
    assert tl.total_N == pytest.approx(tb.total_N * 0.020 / 0.026, rel=2e-3)
    for f, t in tb.tensions_N.items():
        assert tl.tensions_N[f] == pytest.approx(t * 0.020 / 0.026, rel=2e-3, abs=1e-6)
    assert kl.cable.wrist_angle_for_fold(0.5) == pytest.approx(1.3 * kb.cable.wrist_angle_for_fold(0.5), rel=1e-12)


def test_a_variant_may_string_its_fingers_as_printed(tmp_path):
    """finger_model: tendon in a variant: its hand's fingers wrap (the base keeps the cam)."""
    base_v, tendon_v = load_variants(_variants_file(tmp_path, {"b": {}, "t": {"finger_model": "tendon"}}))
    assert (base_v.config.finger_model, tendon_v.config.finger_model) == ("coupled", "tendon")


@pytest.mark.parametrize("changes, field", [
    ({"scal": 1.2}, "variants.bad.scal"),
    ({"scale": -1.0}, "variants.bad.scale"),
    ({"mu": "rubber"}, "variants.bad.mu"),
    ({"full_fold_excursion": 0}, "variants.bad.full_fold_excursion"),
    ({"link_lengths": {"index": [0.03, 0.02]}}, "fingers.index.link_lengths"),
    ({"link_lengths": {"wing": [0.03]}}, "variants.bad.link_lengths.wing"),
    ({"cam_multipliers": {"index": [3.0, 0.7]}}, "fingers.index.joint_limits[1]"),
    ({"finger_model": "wrapped"}, "field 'finger_model'"),
])
def test_a_bad_variant_field_is_one_error_naming_it(tmp_path, changes, field):
    with pytest.raises(ConfigError) as e:
        load_variants(_variants_file(tmp_path, {"bad": changes}))
    msg = str(e.value)
    assert field in msg and "\n" not in msg
    if field.startswith("fingers."):
        assert "variant 'bad'" in msg


def test_variants_file_fields_are_checked(tmp_path):
    with pytest.raises(ConfigError, match="unknown field 'varaints'"):
        parse_variants({"base": str(BASE), "varaints": {}})
    with pytest.raises(ConfigError, match="field 'base'"):
        parse_variants({"base": str(tmp_path / "missing.yaml"), "variants": {"a": {}}})
    with pytest.raises(ConfigError, match="field 'variants'"):
        parse_variants({"base": str(BASE), "variants": {}})


def test_the_shipped_variants_file_loads():
    vs = load_variants()
    assert {v.scale for v in vs} >= {0.8, 1.0, 1.2, 1.4} and {v.mu for v in vs} >= {0.3, 0.8}


# ----------------------------------------------------------------------------- the study
def test_rows_are_the_top_k_with_verdict_fields(reference, tasks):
    r, table = reference
    rows = table.to_pylist()
    assert table.column_names == list(COLUMN_NAMES)
    assert r.tasks == 6 and r.run == 6 and r.rows == len(rows) and 6 <= len(rows) <= 18
    assert {(x["variant"], x["object_spec"]) for x in rows} == {(v, o) for v in VARIANTS for o in OBJECTS}
    for t in tasks:
        mine = [x for x in rows if x["task"] == t.index]
        assert [x["rank"] for x in mine] == list(range(len(mine)))
        assert all(x["pair_seed"] == pair_seed(0, t.variant.name, t.object_spec) for x in mine)
        assert mine[0]["plan_holds"] == mine[0]["holds_in_limit"]
    held = [x for x in rows if x["holds_in_limit"]]
    assert held, "the small study holds something"
    for x in held:
        assert x["holds"] and x["reason_code"] == "ok" and x["cable_tension_N"] <= x["limit_N"]
        assert x["cable_tension_N"] == pytest.approx(sum(x[f"cable_tension_{f}_N"] or 0.0 for f in
                                                         ("thumb", "index", "middle", "ring", "pinky")), rel=1e-9)
        assert x["mu"] == (0.3 if x["variant"] == "base" else 0.8)
        assert len(x["contact_point_m"]) == x["contacts"] == len(x["contact_force_N"])
        touching = [f for f in ("thumb", "index", "middle", "ring", "pinky") if f in x["contact_finger"]]
        s_star = max((x[f"s_contact_{f}"] for f in touching), default=0.0)
        assert x["fold_at_contact"] == pytest.approx(s_star, abs=1e-12)
        # wrist angle = s (dx/ds) / lever arm; dx/ds and the lever arm both scale with the hand
        assert x["wrist_angle_rad"] == pytest.approx(s_star * 0.020 / 0.019, rel=1e-9)
    summary = {s["variant"]: s for s in r.summary}
    for v in VARIANTS:
        assert summary[v]["held"] == sum(1 for x in rows if x["variant"] == v and x["rank"] == 0 and x["plan_holds"])
    assert (r.out_dir / "study.png").stat().st_size > 10_000


def test_the_card_lists_every_column(reference):
    r, table = reference
    card = json.loads((r.out_dir / "dataset.json").read_text())
    names = [c["name"] for c in card["columns"]]
    assert names == table.column_names
    assert all(c["unit"] and c["meaning"] and c["type"] for c in card["columns"])
    assert card["rows"] == table.num_rows
    assert card["versions"]["pyarrow"] and card["versions"]["numpy"]
    assert card["study"]["seed"] == 0 and card["study"]["budget"] == BUDGET
    assert sorted(card["study"]["variants"]) == sorted(VARIANTS)
    assert len(card["pair_seeds"]) == 6 and card["study"]["settings"]["gravity_direction"] == [0.0, -1.0, 0.0]


def test_local_processes_give_the_same_rows(reference, tasks, study_dir):
    rev = list(reversed(tasks))  # order of submission and of completion must not matter
    r = run_study(rev, study_dir / "two", processes=2, progress=False, figure=False)
    assert read_rows(r.paths["dataset"]).equals(reference[1])


def _python(code: str, *args) -> dict:
    """Run ``code`` in a fresh Python process; the JSON of its last line of output."""
    res = subprocess.run([sys.executable, "-c", code, *map(str, args)], cwd=REPO, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


# A fresh process (this one has loaded everything already): the engine's warm-up, then the tasks
# through the local engine, each reporting what it found loaded and what it had to load itself.
_WARM_PROBE = r"""
import json, multiprocessing as mp, sys
from handgrasp_ros.contacts import search
from handgrasp_ros.hand.variants import load_variants
from handgrasp_ros.study import make_tasks, run as study_run
from tests.test_study import BUDGET, OBJECTS, OPTIONS, SETTINGS

real = study_run.run_task

def probe(task):
    before = set(sys.modules)
    kin = study_run._KIN_CACHE.get(f"{task.variant.name}|{task.variant.config!r}")
    warm = kin is not None and kin._pin is not None and id(kin) in search._SOLVERS
    real(task)
    return task.index, sorted(m for m in set(sys.modules) - before if not m.startswith("encodings")), warm

study_run.run_task = probe  # forked workers inherit the patched module
tasks = make_tasks(load_variants(sys.argv[1]), OBJECTS, SETTINGS, BUDGET, OPTIONS)
out = []
start, _ = study_run._run_local(tasks, int(sys.argv[2]), out.append, mp.get_context("fork"))
print(json.dumps({"start_s": start, "tasks": out}))
"""


@pytest.mark.parametrize("processes", [1, 2])
def test_the_engine_warms_up_before_the_first_task(processes, study_dir):
    """The imports and hand models a plan loads on first use are loaded once, by the engine before
    any task (and inherited by the forked workers), not by every worker inside its first task."""
    out = _python(_WARM_PROBE, _variants_file(study_dir), processes)
    assert out["start_s"] > 0  # the warm-up is timed as the engine's start-up, not as a task
    assert sorted(i for i, _, _ in out["tasks"]) == list(range(2 * len(OBJECTS)))
    for index, loaded, warm in out["tasks"]:
        assert warm, f"task {index}: its hand model, Pinocchio model or contact solver was not built beforehand"
        assert loaded == [], f"task {index} imported {loaded}"


# Ray runs in a process of its own: its threads outlive ray.shutdown() (7 here), and a later
# fork in this test process (the local engine, the batch tests on this worker) would copy a
# multi-threaded process.
_RAY_STUDY = r"""
import json, sys
import ray
from handgrasp_ros.hand.variants import load_variants
from handgrasp_ros.study import make_tasks, run_study
from tests.test_study import BUDGET, OBJECTS, OPTIONS, SETTINGS

tasks = make_tasks(load_variants(sys.argv[1]), OBJECTS, SETTINGS, BUDGET, OPTIONS)
r = run_study(tasks, sys.argv[2], engine="ray", processes=2, progress=False, figure=False)
print(json.dumps({"start_s": r.engine_start_s, "stop_s": r.engine_stop_s, "ray_running": ray.is_initialized(),
                  "dataset": str(r.paths["dataset"])}))
"""

_RAY_CLUSTER = r"""
import json, subprocess, sys
import ray

info = ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
try:
    res = subprocess.run([sys.executable, "-m", "handgrasp_ros.cli.main", "study", *sys.argv[1:], "--engine", "ray",
                          "--address", info.address_info["gcs_address"]], capture_output=True, text=True, timeout=600)
finally:
    ray.shutdown()
print(json.dumps({"returncode": res.returncode, "stderr": res.stderr[-3000:]}))
"""


def test_ray_engine_gives_the_same_rows(reference, study_dir):
    pytest.importorskip("ray", reason="Ray is an optional extra (requirements-ray.txt)")
    out = _python(_RAY_STUDY, _variants_file(study_dir), study_dir / "ray")
    assert out["start_s"] > 0
    assert out["stop_s"] > 0 and not out["ray_running"]  # the Ray started for the run is stopped, and timed apart
    assert read_rows(out["dataset"]).equals(reference[1])


def test_ray_address_runs_on_an_existing_cluster(reference, study_dir):
    """--address: the CLI (its own process) joins a 2-CPU Ray cluster started by another process."""
    pytest.importorskip("ray", reason="Ray is an optional extra (requirements-ray.txt)")
    out_dir = study_dir / "ray_address"
    res = _python(_RAY_CLUSTER, *OBJECTS, "--variants", _variants_file(study_dir), "--out", out_dir, *CLI_ARGS)
    assert res["returncode"] == 0, res["stderr"]
    assert read_rows(out_dir / "grasps.parquet").equals(reference[1])


def test_a_folder_of_another_study_is_refused(reference, tasks, study_dir):
    with pytest.raises(StudyError, match="already holds a study"):
        run_study(tasks, study_dir / "one", processes=1, progress=False)
    other = make_tasks([tasks[0].variant], OBJECTS, SETTINGS, BUDGET + 1, OPTIONS)
    with pytest.raises(StudyError, match="different study"):
        run_study(other, study_dir / "one", processes=1, progress=False, resume=True)


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "handgrasp_ros.cli.main", "study", *args], capture_output=True,
                          text=True, cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=600, **kw)


def test_killed_run_resumes_to_the_uninterrupted_rows(reference, study_dir):
    out = study_dir / "killed"
    vfile = _variants_file(study_dir)
    args = [*OBJECTS, "--variants", str(vfile), "--out", str(out), "--processes", "1", *CLI_ARGS]
    proc = subprocess.Popen([sys.executable, "-m", "handgrasp_ros.cli.main", "study", *args], cwd=REPO,
                            env={**os.environ, "PYTHONPATH": str(REPO)}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    chunks = out / "chunks"
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if chunks.is_dir() and any(chunks.glob("task-*.parquet")):
                break
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the run and anything it started
        proc.wait()
    written = sorted(p.name for p in chunks.glob("task-*.parquet"))
    assert 1 <= len(written) < 6, written
    assert not (out / "grasps.parquet").exists()
    before = {p: (chunks / p).stat().st_mtime_ns for p in written}
    res = _cli(*args, "--resume")
    assert res.returncode == 0, res.stderr
    assert f"({6 - len(written)} run, {len(written)} already written)" in res.stdout
    assert {p: (chunks / p).stat().st_mtime_ns for p in written} == before  # skipped, not redone
    assert sorted(p.name for p in chunks.iterdir()) == [f"task-{i:05d}.parquet" for i in range(6)]
    table = read_rows(out / "grasps.parquet")
    keys = list(zip(table.column("task").to_pylist(), table.column("rank").to_pylist()))
    assert len(keys) == len(set(keys))  # no duplicate
    assert table.equals(reference[1])  # no loss, and the CLI's rows are the core's


@pytest.mark.parametrize("args, message", [
    (["box:size=0.03x0.05x0.03", "--variant", "nope"], "--variant 'nope' is not in the variants file"),
    (["cube:size=1"], "unknown shape"),
    (["box:size=0.03x0.05x0.03", "--engine", "local", "--address", "1.2.3.4:6379"], "--address needs --engine ray"),
    (["box:size=0.03x0.05x0.03", "--budget", "0"], "--budget must be >= 1"),
    (["box:size=0.03x0.05x0.03", "--variants", "/nonexistent/variants.yaml"], "cannot read variants file"),
    (["/nonexistent/cup.stl"], "object '/nonexistent/cup.stl'"),
])
def test_cli_bad_input_is_one_line(args, message, tmp_path, capsys):
    assert study_main([*args, "--out", str(tmp_path / "o")]) == 2  # the CLI's main, in this process
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and lines[0].startswith("handgrasp study: error:")
    assert not (tmp_path / "o").exists()  # refused before anything is written


def test_cli_names_the_bad_field_of_a_variants_file(tmp_path):
    vfile = _variants_file(tmp_path, {"ok": {}, "bad": {"scale": 1.2, "friction": 0.8}})
    res = _cli("box:size=0.03x0.05x0.03", "--variants", str(vfile), "--out", str(tmp_path / "o"))  # a real process
    assert res.returncode == 2 and "unknown field 'variants.bad.friction'" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
