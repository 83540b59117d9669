"""The main job: `make demo` runs end to end, stops what it started, and agrees with `handgrasp evaluate`."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _evaluate_args(spec: dict, settings: dict) -> list[str]:
    """`handgrasp evaluate` arguments for a demo object spec."""
    shape = spec["shape"]
    if shape == "ycb":
        obj = f"ycb:{Path(spec['mesh_path']).name}"
        extra = ["--ycb-root", str(Path(spec["mesh_path"]).parent)]
    else:
        keys = {"cylinder": ("radius", "length"), "box": ("size",), "polyhedron": ("seed", "scale")}[shape]
        parts = [f"{k}={'x'.join(str(x) for x in spec[k]) if isinstance(spec[k], list) else spec[k]}" for k in keys]
        obj = f"{shape}:{','.join(parts)}"
        extra = []
    args = [obj, *extra, "--position", *map(str, spec.get("position", [0, 0, 0])),
            "--rpy", *map(str, spec.get("orientation_rpy", [0, 0, 0])),
            "--gravity", *map(str, settings["gravity_direction"]), "--mu", str(settings["mu"]), "--json"]
    if spec.get("mass"):
        args += ["--mass", str(spec["mass"])]
    if spec.get("density"):
        args += ["--density", str(spec["density"])]
    return args


#: Set in the demo's environment, inherited by every process it starts: the process check looks
#: only at processes this test started (the demo puts each node in its own session, so neither
#: the parent pid nor the process group leads back to it; other programs on the machine may run
#: the same node modules).
RUN_TOKEN = f"HANDGRASP_DEMO_TEST_{os.getpid()}_{uuid.uuid4().hex}"


def _our_processes() -> list[str]:
    """Command lines of the live processes that carry this test's RUN_TOKEN in their environment."""
    out = []
    needle = f"HANDGRASP_DEMO_TEST_RUN={RUN_TOKEN}".encode()
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                if needle not in Path(f"/proc/{pid}/environ").read_bytes().split(b"\0"):
                    continue
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                continue
            if cmd and Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z":
                out.append(cmd)
    return out


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("demo")
    env = dict(os.environ, PYTHONPATH=str(REPO), HANDGRASP_DEMO_TEST_RUN=RUN_TOKEN)
    proc = subprocess.run([sys.executable, "-m", "handgrasp_ros.tools.demo"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=420)
    return cwd, proc


def test_demo_succeeds_and_writes_its_outputs(demo_run):
    cwd, proc = demo_run
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    out = cwd / "out"
    assert (out / "handgrasp_demo.rrd").stat().st_size > 10_000
    png = (out / "handgrasp_demo.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000
    # every planned object's candidates are drawn in the PNG (and logged to the plans recording)
    data = json.loads((out / "handgrasp_demo.json").read_text())
    planned = {name: len(p["candidates"]) for name, p in data["plans"].items()}
    assert planned and data["png_candidates"] == planned
    assert (out / "handgrasp_plans.rrd").stat().st_size > 10_000
    for name in ("object", "holds", "closure", "epsilon", "tension N", "% limit"):
        assert name in proc.stdout
    assert "handgrasp_demo.rrd" in proc.stdout


def test_demo_leaves_no_process_behind(demo_run):
    assert demo_run[1].returncode == 0
    assert _our_processes() == []
    # The scan finds a process of this run in a session of its own (as the demo's nodes are).
    probe = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"], start_new_session=True,
                             env=dict(os.environ, HANDGRASP_DEMO_TEST_RUN=RUN_TOKEN))
    try:
        deadline = time.monotonic() + 10
        while not _our_processes() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(_our_processes()) == 1
    finally:
        probe.kill()
        probe.wait()
    assert _our_processes() == []


def test_demo_table_matches_handgrasp_evaluate(demo_run):
    cwd, proc = demo_run
    assert proc.returncode == 0
    data = json.loads((cwd / "out" / "handgrasp_demo.json").read_text())
    rows = {r["object"]: r for r in data["rows"]}
    # every object of config/demo.yaml, the YCB ones from data/ycb/ (no skip in a clone)
    assert {"cup", "box", "polyhedron_7", "tennis_ball", "soup_can"} <= set(rows)
    assert "skipping" not in proc.stdout
    for name, spec in data["objects"].items():
        ev = subprocess.run([sys.executable, "-m", "handgrasp_ros.cli.main", "evaluate", *_evaluate_args(spec, data["settings"])],
                            capture_output=True, text=True, timeout=120, env=dict(os.environ, PYTHONPATH=str(REPO)))
        assert ev.returncode == 0, ev.stderr
        d = json.loads(ev.stdout)
        row = rows[name]
        assert row["holds"] == d["holds"], name
        assert row["force_closure"] == d["force_closure"], name
        assert row["contacts"] == d["num_contacts"], name
        assert row["mass_kg"] == pytest.approx(d["object"]["mass_kg"], rel=1e-6), name
        # The nodes pass contacts as float32 point clouds: agreement to ~1e-5 relative.
        if d["tension"] is not None and d["tension"]["feasible"]:
            assert row["cable_tension_N"] == pytest.approx(d["tension"]["total_N"], rel=1e-4, abs=1e-4), name
        else:
            assert row["cable_tension_N"] is None, name
        if d["epsilon"] is not None:
            assert row["epsilon"] == pytest.approx(d["epsilon"], rel=1e-3, abs=1e-6), name
        assert row["reason"].split(":")[0] == d["reason"].split(":")[0], name
        if d["holds"]:
            # per finger: the one normal force (grasp.finger_wrenches) and tension, table = evaluate
            assert set(row["normal_force_N"]) == set(d["normal_forces_N"]), name
            for f, v in d["normal_forces_N"].items():
                assert row["normal_force_N"][f] == pytest.approx(v, rel=1e-3, abs=1e-3), (name, f)
            for f, v in d["tension"]["tensions_N"].items():
                assert row["finger_tension_N"][f] == pytest.approx(v, rel=1e-3, abs=1e-3), (name, f)
        # the produced-force column is evaluate's --stability produced verdict and the pull it tells
        pe = subprocess.run([sys.executable, "-m", "handgrasp_ros.cli.main", "evaluate", *_evaluate_args(spec, data["settings"]),
                             "--stability", "produced"], capture_output=True, text=True, timeout=120,
                            env=dict(os.environ, PYTHONPATH=str(REPO)))
        assert pe.returncode == 0, pe.stderr
        p = json.loads(pe.stdout)
        assert row["produced"] == p["reason_code"], name
        if p["holds"]:
            assert row["produced_pull_N"] == pytest.approx(p["holding"]["pull_N"], rel=1e-6), name
        else:
            assert row["produced_pull_N"] is None, name
        assert row["produced_simulation"] in ("held", "dropped"), name
