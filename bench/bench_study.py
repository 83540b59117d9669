"""Design study throughput: ``handgrasp_ros.study`` on 1 process, every core (local) and Ray with 2 workers.

Workload: 2 hand variants (``s1.0_pla``, ``s1.0_rubber`` of config/variants.yaml) x seeded random
polyhedra (12 points, half-extents 30 x 45 x 30 mm) plus a box and a cylinder; each pair planned
with budget 40, top 3, a hold probability of the best with 10 samples (~50 grasp evaluations, a task
of ~0.1-0.5 s). Gravity [0, -1, 0], mu of the variant. The same tasks run

1. on 1 process (no pool),
2. on every core (``--engine local``, multiprocessing, fork),
3. on a local Ray of 2 CPUs started for the run (``--engine ray --processes 2``),

each into a fresh folder and in a fresh Python process of its own (as ``handgrasp study`` runs: a
process that has already planned would hand its hand models and loaded objects to the local
pool's forked workers, which Ray's workers cannot inherit), in ``--repeats`` rounds (3) with the
order rotated; grasps/s = grasp evaluations (searches + hold probabilities) / wall time of the
tasks, the engine's start-up and stop excluded (reported apart: the pool's fork and
terminate; a local Ray's ``ray.init`` and the start of its worker actors, which import the
package and build the variants' hand models, and its ``ray.shutdown()``, ~1.2 s on 2 cores),
and end to end with both. The rows of every engine are checked equal to the 1-process rows.
40 polyhedra (84 pairs, ~7 s of tasks on 2 cores): at 20 the round-to-round spread of this
shared machine was larger than the difference measured.

A control runs in every round: as many tasks of pure-Python integer arithmetic (no memory
traffic, no I/O, nothing shared, ~50 ms each) on 1 process and on a pool of every core
(fork). Its every core / 1 process is what this machine gives for work that cannot contend for
anything but the cores themselves; the study's ratio is read against it (``study_over_control``,
the study's scaling as a fraction of the machine's, per round), and its CPU time per task on
every core over on 1 process (``control_cpu_inflation``) says how much slower the same
instructions run when both cores are busy.

And the study's own tasks with no engine at all (``free_*``): one fresh process per core, each
warmed up (``study.warm_up``) and given every 2nd task, run first one after the other (one core
busy) and then at once, started together; no pool, no fork, no chunk writes, nothing shared.
Their in-task CPU at once over one after the other (``free_cpu_inflation``) is how much slower
the study's own computation runs when both cores are busy, and ``2 / free_cpu_inflation``
(``free_ideal_speedup``) the most any engine could get out of 2 cores for these tasks, with
perfect balance and no overhead; ``all_cores_over_free_ideal`` is the local engine's share of it.

``python -m bench.bench_study [--quick] [--json-out FILE]``; :func:`run` returns a dict.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from handgrasp_ros.hand.variants import load_variants  # noqa: E402
from handgrasp_ros.planning import PlanOptions  # noqa: E402
from handgrasp_ros.settings import GraspSettings  # noqa: E402
from handgrasp_ros.study import make_tasks, read_rows, run_study  # noqa: E402

SETTINGS = GraspSettings(gravity_direction=(0.0, -1.0, 0.0))
OPTIONS = PlanOptions(top=3, robust_top=1, robust_samples=10)
BUDGET = 40


def tasks(n_polyhedra: int):
    variants = [v for v in load_variants() if v.name in ("s1.0_pla", "s1.0_rubber")]
    objects = [f"polyhedron:seed={i},scale=0.03x0.045x0.03" for i in range(n_polyhedra)]
    objects += ["box:size=0.03x0.05x0.03", "cylinder:radius=0.02,length=0.08"]
    return make_tasks(variants, objects, SETTINGS, BUDGET, OPTIONS)


def run(quick: bool = False, n_polyhedra: int | None = None, ray: bool = True, repeats: int = 1) -> dict:
    """Each repeat runs every engine once, the order rotated between repeats (a shared machine's
    load drifts); figures are medians over the repeats, ratios the medians of per-repeat ratios."""
    import statistics

    n = n_polyhedra or (6 if quick else 40)
    ts = tasks(n)
    out: dict = {"cores": os.cpu_count(), "pairs": len(ts), "budget": BUDGET, "repeats": repeats,
                 "load_start": os.getloadavg()[0]}
    engines = [("1proc", {"engine": "local", "processes": 1}),
               ("all_cores", {"engine": "local", "processes": os.cpu_count() or 1})]
    if ray:
        try:
            import ray as _  # noqa: F401
            engines.append(("ray2", {"engine": "ray", "processes": 2}))
        except ImportError:
            out["ray"] = "not installed (pip install -r requirements-ray.txt)"
    tables: dict = {}
    per: dict = {}
    with tempfile.TemporaryDirectory() as d:
        for rep in range(repeats):
            order = engines[rep % len(engines):] + engines[: rep % len(engines)]
            for name, kw in order:
                out_dir = Path(d) / f"{name}_{rep}"
                r = _run_fresh(n, kw, out_dir)
                for key in ("grasps_per_s", "tasks_s", "engine_start_s", "engine_stop_s", "end_to_end_grasps_per_s"):
                    per.setdefault(f"{name}_{key}", []).append(r[key])
                per.setdefault(f"{name}_load", []).append(os.getloadavg()[0])
                out["evaluations"], out["rows"] = r["evaluations"], r["rows"]
                tables.setdefault(name, read_rows(r["dataset"]))
            for key, value in engine_free(n, os.cpu_count() or 1).items():
                per.setdefault(f"free_{key}", []).append(value)
            for name, procs in (("control_1proc", 1), ("control_all_cores", os.cpu_count() or 1)):
                wall, cpu = control(procs, len(ts))
                per.setdefault(f"{name}_s", []).append(wall)
                per.setdefault(f"{name}_cpu_per_task_s", []).append(cpu)
    for key, vals in per.items():
        out[key] = statistics.median(vals)
        out[key + "_all"] = vals
    base = tables["1proc"]
    out["rows_equal"] = {k: bool(t.equals(base)) for k, t in tables.items() if k != "1proc"}
    g = {k: per[f"{k}_grasps_per_s"] for k, _ in engines}
    study_ratio = [a / b for a, b in zip(g["all_cores"], g["1proc"])]
    control_ratio = [a / b for a, b in zip(per["control_1proc_s"], per["control_all_cores_s"])]
    out["all_cores_over_1proc"] = statistics.median(study_ratio)
    out["all_cores_over_1proc_all"] = study_ratio
    out["control_all_cores_over_1proc"] = statistics.median(control_ratio)
    out["control_all_cores_over_1proc_all"] = control_ratio
    out["study_over_control"] = statistics.median(a / b for a, b in zip(study_ratio, control_ratio))
    out["control_cpu_inflation"] = statistics.median(
        a / b for a, b in zip(per["control_all_cores_cpu_per_task_s"], per["control_1proc_cpu_per_task_s"]))
    out["all_cores_over_free_ideal"] = statistics.median(a / b for a, b in zip(study_ratio, per["free_ideal_speedup"]))
    if "ray2" in g:
        out["ray2_over_all_cores"] = statistics.median(a / b for a, b in zip(g["ray2"], g["all_cores"]))
    out["load_end"] = os.getloadavg()[0]
    return out


CONTROL_ITERATIONS = 600_000  # ~50 ms of one core per control task


def control_task(n: int) -> float:
    """The control's task: ``n`` steps of pure-Python integer arithmetic; its CPU time, s."""
    c = time.process_time()
    s = 0
    for i in range(n):
        s += i * i % 7
    return time.process_time() - c


def control(processes: int, n_tasks: int) -> tuple[float, float]:
    """``(wall s, mean CPU s per task)`` of ``n_tasks`` control tasks on 1 process or a fork pool
    (started before the clock, as the study's engines are)."""
    import multiprocessing as mp
    import statistics

    work = [CONTROL_ITERATIONS] * n_tasks
    if processes <= 1:
        t0 = time.perf_counter()
        cpu = [control_task(n) for n in work]
        return time.perf_counter() - t0, statistics.mean(cpu)
    with mp.get_context("fork").Pool(processes) as pool:
        pool.map(control_task, [1] * processes)
        t0 = time.perf_counter()
        cpu = list(pool.imap_unordered(control_task, work, chunksize=1))
        return time.perf_counter() - t0, statistics.mean(cpu)


def _start_part(n_polyhedra: int, k: int, parts: int):
    """A fresh process that warms up, runs every ``parts``-th task from ``k`` when told to, and
    prints its in-task CPU and wall time (``--part``)."""
    import subprocess

    spec = json.dumps({"n": n_polyhedra, "k": k, "parts": parts})
    p = subprocess.Popen([sys.executable, "-m", "bench.bench_study", "--part", spec], cwd=REPO, text=True,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=dict(os.environ, PYTHONPATH=str(REPO)))
    if p.stdout.readline().strip() != "ready":
        raise RuntimeError(f"--part {spec} did not start (exit {p.wait()})")
    return p


def _go(procs) -> list[dict]:
    for p in procs:
        p.stdin.write("go\n")
        p.stdin.flush()
    return [json.loads(p.communicate(timeout=1800)[0].strip().splitlines()[-1]) for p in procs]


def engine_free(n_polyhedra: int, parts: int) -> dict:
    """The study's tasks split over ``parts`` fresh processes, run one after the other and then
    at once (see the module docstring); CPU and wall times both ways."""
    alone = [_go([_start_part(n_polyhedra, k, parts)])[0] for k in range(parts)]
    together = _go([_start_part(n_polyhedra, k, parts) for k in range(parts)])
    cpu_alone, cpu_together = sum(a["cpu_s"] for a in alone), sum(a["cpu_s"] for a in together)
    return {"cpu_alone_s": cpu_alone, "cpu_together_s": cpu_together, "cpu_inflation": cpu_together / cpu_alone,
            "ideal_speedup": parts * cpu_alone / cpu_together,
            "speedup": sum(a["wall_s"] for a in alone) / max(a["wall_s"] for a in together)}


def _part(spec: str) -> None:
    from threadpoolctl import threadpool_limits

    from handgrasp_ros.study import run_task, warm_up
    from handgrasp_ros.study.run import _variants_of

    a = json.loads(spec)
    ts = tasks(a["n"])[a["k"]::a["parts"]]
    threadpool_limits(limits=1)  # as the pool's workers
    warm_up(_variants_of(ts))  # as the engines do, before the clock
    print("ready", flush=True)
    sys.stdin.readline()
    cpu, t0 = 0.0, time.perf_counter()
    for t in ts:
        c = time.process_time()
        run_task(t)
        cpu += time.process_time() - c
    print(json.dumps({"cpu_s": cpu, "wall_s": time.perf_counter() - t0}))


def _run_fresh(n_polyhedra: int, kw: dict, out_dir: Path) -> dict:
    """One engine's study in a fresh Python process (``--one``); its figures as a dict."""
    import subprocess

    cmd = [sys.executable, "-m", "bench.bench_study", "--one", json.dumps({"n": n_polyhedra, "kw": kw,
                                                                           "out": str(out_dir)})]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=1800,
                          env=dict(os.environ, PYTHONPATH=str(REPO)))
    if proc.returncode != 0:
        raise RuntimeError(f"{kw}: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _one(spec: str) -> None:
    a = json.loads(spec)
    r = run_study(tasks(a["n"]), Path(a["out"]), progress=False, figure=False, **a["kw"])
    print(json.dumps({"grasps_per_s": r.grasps_per_s, "tasks_s": r.wall_s, "engine_start_s": r.engine_start_s,
                      "engine_stop_s": r.engine_stop_s,
                      "end_to_end_grasps_per_s": r.evaluations / (r.wall_s + r.engine_start_s + r.engine_stop_s),
                      "evaluations": r.evaluations, "rows": r.rows, "dataset": str(r.paths["dataset"])}))


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] in ("--one", "--part"):
        (_one if sys.argv[1] == "--one" else _part)(sys.argv[2])
        sys.exit(0)
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-ray", action="store_true", help="skip the Ray engine")
    ap.add_argument("--repeats", type=int, default=3, help="rounds of every engine (default 3)")
    ap.add_argument("--json-out", type=Path, help="also write the result dict to this file")
    a = ap.parse_args()
    res = run(quick=a.quick, ray=not a.no_ray, repeats=a.repeats)
    if a.json_out:
        a.json_out.write_text(json.dumps(res))
    print(json.dumps(res, indent=1))
