"""Run every benchmark, print one table, write bench/results.json and BENCHMARKS.md.

``python -m bench.run [--quick] [--only a,b] [--repeats N]`` (``make bench`` runs it). Each
benchmark module has ``run(...) -> dict``; this runner calls each one ``repeats`` times (ROS
ones fewer: they are long), pulls its headline figures, and reports min / median / max over
the repeats. A ratio against a baseline is computed inside each repeat from figures measured
in that same repeat, then summarised the same way. One colcon build serves every ROS
benchmark. The load average is recorded at the start and the end: on a shared 2-core machine
it explains most of the spread.

Not part of the test suite.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import platform
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from handgrasp_ros.resources import installed_versions  # noqa: E402  (after the path set-up)

RESULTS = REPO / "bench" / "results.json"
REPORT = REPO / "BENCHMARKS.md"

Fig = tuple[str, str, float]          # (figure, unit, value)
Ratio = tuple[str, float, str]        # (ratio, value, baseline)


# ------------------------------------------------------------------------------ benchmarks
def _first_contact(ctx) -> dict:
    from bench import bench_first_contact
    return bench_first_contact.run(n_objects=10 if ctx["quick"] else 30)


def _first_contact_figs(r) -> tuple[list[Fig], list[Ratio]]:
    f = [(f"first contact, 5 fingers, ours compiled (median over {r['objects']} polyhedra)", "ms", r["ours_median_ms"]),
         ("first contact, 5 fingers, the same search in Python", "ms", r["python_median_ms"]),
         ("first contact, 5 fingers, Hwang 2025 grid 0.02 rad", "ms", r["grid_median_ms"])]
    q = [("Hwang 2025 grid / ours (polyhedra)", r["grid_over_ours"], "Hwang 2025 grid search, same objects"),
         ("Python search / compiled (polyhedra)", r["python_over_ours"], "the same search in Python, same objects")]
    if "ours_evals_per_hand" in r:
        f.append(("first contact, distance evaluations per hand", "count", r["ours_evals_per_hand"]))
    if "ycb_ours_median_ms" in r:
        f += [(f"first contact on {r['ycb']} ({r['ycb_faces']} faces), ours compiled", "ms", r["ycb_ours_median_ms"]),
              (f"first contact on {r['ycb']}, the same search in Python", "ms", r["ycb_python_median_ms"]),
              (f"first contact on {r['ycb']}, Hwang 2025 grid", "ms", r["ycb_grid_median_ms"])]
        q += [(f"Hwang 2025 grid / ours ({r['ycb']})", r["ycb_grid_median_ms"] / r["ycb_ours_median_ms"], "Hwang 2025 grid search"),
              (f"Python search / compiled ({r['ycb']})", r["ycb_python_median_ms"] / r["ycb_ours_median_ms"],
               "the same search in Python")]
    return f, q


def _evaluate(ctx) -> dict:
    from bench import bench_evaluate
    return bench_evaluate.run(repeat=5 if ctx["quick"] else 20)


def _evaluate_figs(r):
    f = [("evaluate_grasp, demo objects (median over objects)", "ms", r["median_total_ms"]),
         ("evaluate_grasp without epsilon, demo objects (median over objects)", "ms", r["median_total_no_epsilon_ms"]),
         ("  of which close (first contacts)", "ms", r["median_close_ms"]),
         ("  of which analyse (G, QP, closure, epsilon, tension)", "ms", r["median_analyse_ms"])]
    return f, []


def _ik(ctx) -> dict:
    from bench import bench_ik
    return bench_ik.run(n=2000 if ctx["quick"] else 10_000)


def _ik_figs(r):
    f = [("IK FABRIK, median per target", "us", r["fabrik"]["median_us"]),
         ("IK FABRIK, success", "%", 100 * r["fabrik"]["success"]),
         ("IK Pinocchio DLS, median per target", "us", r["dls"]["median_us"]),
         ("IK Pinocchio DLS, success", "%", 100 * r["dls"]["success"]),
         ("FK of the whole hand, median", "us", r["fk_hand_median_us"])]
    return f, [("DLS / FABRIK time", r["dls"]["median_us"] / r["fabrik"]["median_us"], "damped least squares, same targets")]


def _qp(ctx) -> dict:
    from bench import bench_grasp_qp
    return bench_grasp_qp.run(n=60 if ctx["quick"] else 200)


def _qp_figs(r):
    o = r["osqp_m8"]
    f = [("force QP m=8 (NNLS path, OSQP fallback), median", "us", 1e6 * o["median_time_s"]),
         ("force QP m=8, median gap to the exact cone", "%", 100 * o["median_gap"]),
         ("exact cone (Clarabel SOCP), median", "us", 1e6 * r["clarabel_socp"]["median_time_s"]),
         ("SLSQP m=8, median", "us", 1e6 * r["slsqp_m8"]["median_time_s"]),
         ("analyse_grasp, no epsilon, median", "ms", 1e3 * r["analyse_grasp_no_eps_s"]["median"]),
         ("analyse_grasp, with epsilon, median", "ms", 1e3 * r["analyse_grasp_eps_s"]["median"]),
         ("epsilon in analyse_grasp (nearest-facet search), median", "ms", 1e3 * r["epsilon_s"]["median"]),
         ("epsilon alone, nearest-facet search, median", "ms", 1e3 * r["epsilon_nearest_facet_s"]["median"]),
         ("epsilon from the whole 6-D hull (previous method; the volume needs it), median", "ms",
          1e3 * r["epsilon_whole_hull_s"]["median"])]
    q = [("whole hull / nearest-facet search (epsilon)",
          r["epsilon_whole_hull_s"]["median"] / r["epsilon_nearest_facet_s"]["median"],
          "scipy ConvexHull of all primitive wrenches, same sets"),
         ("exact cone / QP time", r["clarabel_socp"]["median_time_s"] / o["median_time_s"], "Clarabel SOCP, same problems"),
         ("SLSQP / QP time", r["slsqp_m8"]["time_ratio_vs_osqp"], "scipy SLSQP, same pyramids")]
    return f, q


def _rerun(ctx) -> dict:
    from bench import bench_rerun
    return bench_rerun.run()


def _rerun_figs(r):
    return [("Rerun hand frame (FK + log), median", "us", r["hand_frame_us_median"]),
            ("Rerun hand frame, mean incl. batched sends", "us", r["hand_frame_us_mean"]),
            ("Rerun grasp frame (contacts, cones, forces, verdict), median", "us", r["grasp_frame_us_median"]),
            ("Rerun recording at 100 Hz, hand frames", "kB/s", r["bytes_per_s_100hz"] / 1e3)], []


def _cable_rate(ctx) -> dict:
    from bench import bench_cable_rate
    return bench_cable_rate.run(quick=ctx["quick"], install=ctx["install"]())


def _cable_rate_figs(r):
    f = []
    for x in r["joint_states_rate"]:
        f.append((f"cable_node joint states at {x['rate_hz']:.0f} Hz: received / sent", "ratio", x["received_over_sent"]))
        f.append((f"cable_node joint states at {x['rate_hz']:.0f} Hz: delivered", "Hz", x["delivered_hz"]))
    return f, []


def _kin_node(ctx) -> dict:
    from bench import bench_kinematics_node
    return bench_kinematics_node.run(n=1000 if ctx["quick"] else 3000, install=ctx["install"]())


def _kin_node_figs(r):
    f = []
    for x in r["runs"]:
        rate = "flood" if x["rate_hz"] is None else f"{x['rate_hz']:.0f} Hz"
        f.append((f"kinematics_node alone, {rate} in: fingertips out", "msg/s", x["throughput_hz"]))
        f.append((f"kinematics_node alone, {rate} in: lost", "msgs", x["lost"]))
    return f, []


def _bags(ctx) -> dict:
    from bench import bench_bags
    return bench_bags.run(quick=ctx["quick"], install=ctx["install"]())


def _bags_figs(r):
    return [("bag_recorder, most msgs/s with nothing lost", "msg/s", r["recorder_max_lossless_msgs_per_s"]),
            ("bag_player, top rate factor with nothing lost (100 Hz bag)", "x", r["player_max_lossless_rate_factor"])] + [
            (f"bag_recorder in the pipeline at {x['rate_hz']:.0f} Hz: messages a subscriber got, missing from the bag",
             "msgs", x["lost"]) for x in r.get("recorder_in_pipeline", [])], []


def _latency(ctx) -> dict:
    from bench import bench_pipeline_latency
    return bench_pipeline_latency.run(quick=ctx["quick"], install=ctx["install"]())


def _latency_figs(r):
    f = []
    for x in r["runs"]:
        rate = f"{x['rate_hz']:.0f} Hz"
        f += [(f"pipeline wrist angle -> verdict at {rate}: median", "ms", x["median_ms"]),
              (f"pipeline wrist angle -> verdict at {rate}: p99", "ms", x["p99_ms"]),
              (f"pipeline at {rate}: inputs without a verdict (dropped)", "msgs", x["dropped"]),
              (f"pipeline at {rate}: median to /grasp/joint_states (contact_node)", "ms",
               x["stages"]["contact_node"]["latency_ms_median"])]
    return f, []


def _throughput(ctx) -> dict:
    from bench import bench_throughput
    return bench_throughput.run(quick=ctx["quick"], install=ctx["install"]())


def _throughput_figs(r):
    f = [(f"pipeline: highest input rate with every stage keeping up (limiting: {r['limiting_stage']})", "Hz",
          r["pipeline_max_rate_hz"])]
    for s, v in r["stage_max_rate_hz"].items():
        f.append((f"  {s}: highest rate kept up", "Hz", v))
    # CPU at the highest rate everything kept up (else the lowest rate), and peak RSS
    ok = [x for x in r["runs"] if x["rate_hz"] <= max(r["pipeline_max_rate_hz"], r["rates_hz"][0])]
    ref = ok[-1]
    for k, u in ref["usage"].items():
        f.append((f"  {k}: CPU at {ref['rate_hz']:.0f} Hz input", "% core", u["cpu_percent"]))
    for k, v in r["peak_rss_MB"].items():
        f.append((f"  {k}: peak RSS", "MB", v))
    for k, v in r.get("anon_rss_MB", {}).items():  # of which, at the end of a rate: anonymous / file-backed
        f.append((f"  {k}: RSS anonymous (heap, Python objects)", "MB", v))
        f.append((f"  {k}: RSS file-backed (shared libraries; page-cache dependent)", "MB", r["file_rss_MB"][k]))
    return f, []


def _in_fresh_process(module: str, ctx, timeout: float, quick_args: tuple[str, ...] = ("--quick",)) -> dict:
    """``python -m <module> --json-out F [quick_args]`` in a fresh process; its result dict. This
    process runs threads (Rerun, rclpy) by now, so a pool here would have to spawn (re-import the
    core in every worker) instead of fork."""
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "result.json"
        cmd = [sys.executable, "-m", module, "--json-out", str(out)] + (list(quick_args) if ctx["quick"] else [])
        subprocess.run(cmd, cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)), check=True,
                       stdout=subprocess.DEVNULL, timeout=timeout)
        return json.loads(out.read_text())


def _batch(ctx) -> dict:
    return _in_fresh_process("bench.bench_batch", ctx, timeout=900)


def _batch_figs(r):
    f = [("batch, 1 process", "grasps/s", r["grasps_per_s_1proc"]),
         ("batch, 2 processes", "grasps/s", r["grasps_per_s_2proc"]),
         (f"batch, {r['full_polyhedra']} polyhedra x 4 poses on every core", "grasps/s", r["grasps_per_s_all_cores"]),
         (f"batch, {r['full_jobs']} grasps on every core: wall", "s", r["full_seconds"])]
    return f, [("2 processes / 1 process (scaling)", r["speedup_2_over_1"], "the same jobs in one process")]


def _study(ctx) -> dict:
    return _in_fresh_process("bench.bench_study", ctx, timeout=1800)  # its Ray is started and stopped there


def _study_figs(r):
    f = [(f"design study ({r['pairs']} pairs, budget {r['budget']}), 1 process", "grasps/s", r["1proc_grasps_per_s"]),
         (f"design study, every core ({r['cores']}, local)", "grasps/s", r["all_cores_grasps_per_s"])]
    q = [("study every core / 1 process", r["all_cores_over_1proc"], "the same tasks in one process"),
         ("control (pure-Python arithmetic) every core / 1 process", r["control_all_cores_over_1proc"],
          "the same control tasks in one process: what this machine gives"),
         ("study scaling / control scaling", r["study_over_control"], "the control, same round"),
         ("control CPU per task, every core / 1 process", r["control_cpu_inflation"],
          "the same instructions with one core busy"),
         ("study tasks with no engine, 2 processes at once: CPU / one after the other", r["free_cpu_inflation"],
          "the same tasks with one core busy"),
         ("study tasks with no engine: most any engine gets from 2 cores (2 / CPU ratio)", r["free_ideal_speedup"],
          "1 process, perfect balance, no overhead"),
         ("study every core / that most", r["all_cores_over_free_ideal"], "the tasks with no engine, same round")]
    if "ray2_grasps_per_s" in r:
        f += [("design study, Ray 2 workers (local cluster)", "grasps/s", r["ray2_grasps_per_s"]),
              ("Ray start-up (ray.init, local 2-CPU cluster)", "s", r["ray2_engine_start_s"]),
              ("Ray stop (ray.shutdown, after the last result)", "s", r["ray2_engine_stop_s"]),
              ("design study, Ray 2 workers, start and stop included", "grasps/s",
               r["ray2_end_to_end_grasps_per_s"])]
        q.append(("study Ray 2 workers / local every core", r["ray2_over_all_cores"], "local engine, same tasks"))
    return f, q


def _reasons(ctx) -> dict:
    return _in_fresh_process("bench.bench_reasons", ctx, timeout=1800, quick_args=("--seeds", "50"))  # its pool forks


def _reasons_figs(r):
    n = r["presentations"]
    f = [(f"{n} random presentations, 2 processes", "grasps/s", r["grasps_per_s"]),
         ("solver failures", "count", r["solver_failures"])]
    f += [(f"reason {k}", "count", v) for k, v in r["reasons"].items()]
    f += [("verdicts the exact cone overturned", "count", sum(r["verdicts_changed_by_exact_cone"].values())),
          ("exact-cone confirmation per confirmed grasp", "ms", r["exact_cone_ms_per_confirmed_row"]),
          ("exact-cone confirmation, share of evaluation time", "%", 100 * r["exact_cone_share_of_evaluation"])]
    return f, []


def _nodes(ctx) -> dict:
    from bench import profile_nodes
    return profile_nodes.run(n=300 if ctx["quick"] else 600)


def _nodes_figs(r):
    f = []
    for k, v in r["nodes"].items():
        f.append((f"{k} callback, median", "ms", v["median_ms"]))
        f.append((f"{k} callback, p99", "ms", v["p99_ms"]))
        f.append((f"{k}: input rate one core could serve (1 / mean)", "Hz", v["max_rate_hz"]))
    f.append(("grasp_node: full analyses per 100 inputs (the rest republished)", "count",
              100.0 * r["grasp_analyses"] / r["inputs"]))
    return f, []


def _planner(ctx) -> dict:
    from bench import bench_planner
    return bench_planner.run(quick=ctx["quick"])


def _planner_figs(r):
    f, q = [], []
    for key, label in (("polyhedra", "polyhedra 0-99"), ("ycb", "YCB objects")):
        if key not in r:
            continue
        c = r[key]
        for st in ("ours", "random", "anneal"):
            f.append((f"planner {st}, {label}: holding in-limit grasp found", "%", 100.0 * c[st]["fraction_holding"]))
            f.append((f"planner {st}, {label}: evaluations to the first hold (mean, misses = budget+1)", "count",
                      c[st]["first_hold_mean_with_misses"]))
            f.append((f"planner {st}, {label}: best tension (median over objects all hold)", "N",
                      c[st]["best_tension_median_N"]))
        q += [(f"evaluations to first hold, random / ours ({label})", c["first_hold_random_over_ours"], "uniform random, same budget"),
              (f"evaluations to first hold, annealing / ours ({label})", c["first_hold_anneal_over_ours"], "simulated annealing, same budget")]
    f.append(("planner: demo objects, full plan (top 20 + P(hold) of top 5 x 25), median wall", "s", r["demo"]["plan_time_median_s"]))
    f.append(("planner: demo objects, full plan, median CPU", "s", r["demo"]["plan_cpu_median_s"]))
    return f, q


#: (key, title, run, figures, repeats quick, repeats full)
BENCHES: list[tuple[str, str, Callable, Callable, int, int]] = [
    ("first_contact", "First contact vs Hwang 2025's grid", _first_contact, _first_contact_figs, 1, 2),
    ("evaluate", "Full grasp evaluation", _evaluate, _evaluate_figs, 2, 3),
    ("ik", "FABRIK vs damped least squares", _ik, _ik_figs, 2, 3),
    ("grasp_qp", "Force QP vs exact cone vs SLSQP", _qp, _qp_figs, 2, 3),
    ("rerun", "Rerun logging", _rerun, _rerun_figs, 1, 3),
    ("batch", "Batch evaluation (multiprocessing)", _batch, _batch_figs, 1, 1),
    ("planner", "Grasp planner vs random vs annealing (same budget)", _planner, _planner_figs, 1, 1),
    ("study", "Design study: local engine vs Ray", _study, _study_figs, 1, 1),
    ("reasons", "Verdict reasons and solvers over random presentations", _reasons, _reasons_figs, 1, 1),
    ("cable_rate", "cable_node joint-state rate", _cable_rate, _cable_rate_figs, 1, 1),
    ("kinematics_node", "kinematics_node across processes", _kin_node, _kin_node_figs, 1, 1),
    ("bags", "Bag recorder and player", _bags, _bags_figs, 1, 1),
    ("nodes", "Node callbacks in one process (service time, no transport)", _nodes, _nodes_figs, 1, 3),
    ("pipeline_latency", "ROS pipeline latency", _latency, _latency_figs, 1, 2),
    ("throughput", "ROS pipeline throughput, CPU, RSS", _throughput, _throughput_figs, 1, 1),
]


#: Hot spots found by profiling and fixed (issue 8, item 5); the "after" figures are this run's.
HOTSPOTS = [
    "## Hot spots fixed", "",
    "Profiled with `python -m bench.profile_nodes --profile grasp_node` (cProfile of the node callbacks, "
    "in one process, over the pipeline's sweep).",
    "",
    "- **grasp_node rebuilt every output message for every contact cloud**, even when the contact set was "
    "unchanged and the analysis itself was cached (21 analyses per 600 inputs): `markers_msg` alone "
    "(~100 `Point`s, 8-edge cones per contact) took ~6 ms of the ~8 ms profiled per message, the verdict "
    "and the 7 wrenches most of the rest. Now the messages are built once per analysis and only re-stamped "
    "(`GraspNode._messages` / `_send`), and the markers, volatile and for viewers only, are skipped while "
    "nothing subscribes to `/grasp/markers`. Same topics, same content, same stamps; tests/integration/"
    "test_grasp_node.py passes. grasp_node callback median **3.68 ms -> 0.50 ms** (1 / mean: 282 Hz -> 751 Hz "
    "on one core), measured with `bench.profile_nodes` before and after the change on this machine at a load "
    "of ~4; see the *Node callbacks* table below for this run's figure.",
]


# ------------------------------------------------------------------------------ machine
def _versions() -> dict:
    return installed_versions(("numpy", "scipy", "pin", "python-fcl", "coal", "osqp", "clarabel", "trimesh",
                               "rerun-sdk", "rosbags", "ros-jazzy-rclpy", "ros-jazzy-rmw-fastrtps-cpp"))


def _machine() -> dict:
    cpu = "?"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    mem = "?"
    try:
        mem = f"{int(next(line.split()[1] for line in open('/proc/meminfo') if line.startswith('MemTotal'))) / 1e6:.1f} GB"
    except (OSError, StopIteration):
        pass
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True).stdout.strip()
        dirty = bool(subprocess.run(["git", "status", "--porcelain"], cwd=REPO, capture_output=True, text=True).stdout.strip())
    except OSError:
        commit, dirty = "?", False
    return {"host": socket.gethostname(), "cpu": cpu, "cores": os.cpu_count(), "memory": mem,
            "os": f"{platform.system()} {platform.release()}", "git": commit + (" (uncommitted changes)" if dirty else ""),
            "ros_domain_id": os.environ.get("ROS_DOMAIN_ID", "0")}


def _summary(values: list[float]) -> dict:
    v = [x for x in values if isinstance(x, (int, float)) and not (isinstance(x, float) and math.isnan(x))]
    if not v:
        return {"min": math.nan, "median": math.nan, "max": math.nan, "n": 0}
    return {"min": min(v), "median": statistics.median(v), "max": max(v), "n": len(v)}


def _fmt(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "nan"
    a = abs(x)
    if a == 0 or (a >= 0.01 and a < 1e5):
        return f"{x:.3g}" if a < 100 else f"{x:.0f}"
    return f"{x:.3g}"


# ------------------------------------------------------------------------------ main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.run", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller problems and fewer repeats (~3-4 minutes)")
    ap.add_argument("--only", help="comma-separated benchmark keys: " + ",".join(b[0] for b in BENCHES))
    ap.add_argument("--repeats", type=int, help="repeats of every benchmark (default: per benchmark)")
    args = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # finally-blocks stop the node processes
    os.environ.setdefault("ROS_DOMAIN_ID", "0")
    only = set(args.only.split(",")) if args.only else None
    benches = [b for b in BENCHES if only is None or b[0] in only]

    t_start = time.monotonic()
    meta = {"date": dt.datetime.now().astimezone().isoformat(timespec="seconds"), "mode": "quick" if args.quick else "full",
            "machine": _machine(), "versions": _versions(), "loadavg_start": os.getloadavg()}
    print(f"bench: {meta['mode']} run on {meta['machine']['host']} ({meta['machine']['cores']} cores), "
          f"load average {' '.join(f'{x:.2f}' for x in meta['loadavg_start'])}", flush=True)
    tmp = tempfile.TemporaryDirectory(prefix="handgrasp_bench_")
    install_cache: dict = {}

    def install() -> Path:
        if "path" not in install_cache:
            from bench.pipeline_common import build
            t = time.monotonic()
            install_cache["path"] = build(Path(tmp.name) / "ws")
            install_cache["seconds"] = time.monotonic() - t
        return install_cache["path"]

    ctx = {"quick": args.quick, "install": install}
    results: dict = {}
    rows: list[dict] = []
    try:
        for key, title, fn, figs, rq, rf in benches:
            reps = args.repeats or (rq if args.quick else rf)
            raw, figvals, ratiovals, errors = [], {}, {}, []
            t0 = time.monotonic()
            for rep in range(reps):
                print(f"  {key} ({rep + 1}/{reps}) ...", flush=True)
                try:
                    r = fn(ctx)
                except KeyboardInterrupt:
                    raise
                except Exception as e:  # keep going: one broken benchmark must not lose the others
                    errors.append(f"{type(e).__name__}: {e}")
                    traceback.print_exc()
                    continue
                raw.append(r)
                fs, qs = figs(r)
                for name, unit, v in fs:
                    figvals.setdefault((name, unit), []).append(float(v))
                for name, v, base in qs:
                    ratiovals.setdefault((name, base), []).append(float(v))
            seconds = time.monotonic() - t0
            results[key] = {"title": title, "repeats": reps, "seconds": seconds, "errors": errors, "raw": raw,
                            "figures": [{"figure": n, "unit": u, "values": v, **_summary(v)} for (n, u), v in figvals.items()],
                            "ratios": [{"ratio": n, "baseline": b, "values": v, **_summary(v)} for (n, b), v in ratiovals.items()]}
            for fgr in results[key]["figures"]:
                rows.append({"bench": key, "name": fgr["figure"], "unit": fgr["unit"], **fgr})
            for q in results[key]["ratios"]:
                rows.append({"bench": key, "name": q["ratio"], "unit": "x", **q})
            print(f"  {key}: {seconds:.0f} s" + (f", {len(errors)} error(s)" if errors else ""), flush=True)
    finally:
        tmp.cleanup()
    meta["loadavg_end"] = os.getloadavg()
    meta["total_seconds"] = time.monotonic() - t_start
    meta["colcon_build_seconds"] = install_cache.get("seconds")

    table = _table(rows)
    print()
    print(table)
    print(f"\ntotal {meta['total_seconds']:.0f} s; load average start {meta['loadavg_start'][0]:.2f}, "
          f"end {meta['loadavg_end'][0]:.2f}")
    RESULTS.write_text(json.dumps({"meta": meta, "results": results}, indent=1, default=str, allow_nan=True))
    REPORT.write_text(_markdown(meta, results, rows))
    print(f"wrote {RESULTS.relative_to(REPO)} and {REPORT.relative_to(REPO)}")
    return 1 if any(r["errors"] for r in results.values()) else 0


def _table(rows: list[dict]) -> str:
    w = max([len(r["name"]) for r in rows] + [10])
    lines = [f"{'bench':<17} {'figure':<{w}} {'unit':>9} {'min':>9} {'median':>9} {'max':>9} {'n':>2}"]
    for r in rows:
        lines.append(f"{r['bench']:<17} {r['name']:<{w}} {r['unit']:>9} {_fmt(r['min']):>9} {_fmt(r['median']):>9} "
                     f"{_fmt(r['max']):>9} {r['n']:>2}")
    return "\n".join(lines)


def _markdown(meta: dict, results: dict, rows: list[dict]) -> str:
    m, v = meta["machine"], meta["versions"]
    la0, la1 = meta["loadavg_start"], meta["loadavg_end"]
    out = ["# Benchmarks", "",
           f"Written by `make bench` (`python -m bench.run{' --quick' if meta['mode'] == 'quick' else ''}`) on "
           f"{meta['date']}; {meta['mode']} run, {meta['total_seconds']:.0f} s in all. Raw numbers: "
           "[`bench/results.json`](bench/results.json). Each figure is summarised over the repeats of its benchmark "
           "(`n`): min / median / max; a ratio is computed within each repeat against a baseline measured in the same "
           "repeat. Not part of the tests; the figures depend on the machine and on its load.", "",
           "## Machine", "",
           f"- {m['host']}: {m['cpu']}, {m['cores']} cores, {m['memory']}, {m['os']}",
           f"- load average (1/5/15 min) at the start {la0[0]:.2f} / {la0[1]:.2f} / {la0[2]:.2f}, at the end "
           f"{la1[0]:.2f} / {la1[1]:.2f} / {la1[2]:.2f} (a load above the core count means other work shared the CPUs)",
           f"- commit {m['git']}; ROS_DOMAIN_ID {m['ros_domain_id']}; colcon build "
           + (f"{meta['colcon_build_seconds']:.0f} s" if meta.get("colcon_build_seconds") else "not needed"),
           "- versions: " + ", ".join(f"{k} {x}" for k, x in v.items()), ""]
    for key, res in results.items():
        module = "profile_nodes" if key == "nodes" else f"bench_{key}"
        out += [f"## {res['title']} (`bench/{module}.py`)", ""]
        doc = _module_doc(key)
        if doc:
            out += [doc, ""]
        out += [f"{res['repeats']} repeat(s), {res['seconds']:.0f} s.", ""]
        if res["errors"]:
            out += ["**Errors:** " + "; ".join(res["errors"]), ""]
        out += ["| figure | unit | min | median | max | n |", "|---|---|---:|---:|---:|---:|"]
        for r in [r for r in rows if r["bench"] == key]:
            name = r["name"] + (f" (vs {r['baseline']})" if "baseline" in r else "")
            out.append(f"| {name.strip()} | {r['unit']} | {_fmt(r['min'])} | {_fmt(r['median'])} | {_fmt(r['max'])} | {r['n']} |")
        out.append("")
        extra = _extra(key, res)
        if extra:
            out += extra + [""]
    return "\n".join(out)


def _module_doc(key: str) -> str:
    import importlib

    name = {"nodes": "profile_nodes"}.get(key, f"bench_{key}")
    try:
        doc = importlib.import_module(f"bench.{name}").__doc__ or ""
    except Exception:
        return ""
    paras = [p.strip() for p in doc.strip().split("\n\n")]
    keep = [p for p in paras if not p.startswith("``python") and not p.startswith("Run:") and "returns" not in p[:40]]
    return " ".join(" ".join(p.split()) for p in keep[:2])


def _extra(key: str, res: dict) -> list[str]:
    if not res["raw"]:
        return []
    r = res["raw"][-1]
    if key == "pipeline_latency":
        lines = ["Last repeat, per stage (latency from the wrist-angle publish, ms):", "",
                 "| rate | stage | in | out | dropped | median | p99 | max |", "|---|---|---:|---:|---:|---:|---:|---:|"]
        for x in r["runs"]:
            for s, d in x["stages"].items():
                lines.append(f"| {x['rate_hz']:.0f} Hz | {s} | {d['in']} | {d['out']} | {d['dropped']} | "
                             f"{_fmt(d['latency_ms_median'])} | {_fmt(d['latency_ms_p99'])} | {_fmt(d['latency_ms_max'])} |")
        lines += ["", f"Target (median <= 5 ms at 100 Hz, nothing dropped) met: **{'yes' if r['target_met_100hz'] else 'no'}**."]
        return lines
    if key == "throughput":
        st = list(r["stage_max_rate_hz"])
        lines = [f"Per rate: dropped / p99 latency ms per stage (keeps up = nothing dropped and p99 <= {r['keep_up_p99_ms']:g} ms), "
                 "CPU % of one core and RSS:", "",
                 "| rate | " + " | ".join(st) + " | CPU % (cable, contact, grasp, kinematics, driver) | RSS MB |",
                 "|---|" + "---|" * len(st) + "---|---|"]
        for x in r["runs"]:
            cells = [f"{x['stages'][s]['dropped']} / {_fmt(x['stages'][s]['latency_ms_p99'])}"
                     + ("" if x["stages"][s]["keeps_up"] else " ✗") for s in st]
            cpu = ", ".join(f"{u['cpu_percent']:.0f}" for u in x["usage"].values())
            rss = ", ".join(f"{u['rss_MB']:.0f}" for u in x["usage"].values())
            lines.append(f"| {x['rate_hz']:.0f} Hz | " + " | ".join(cells) + f" | {cpu} | {rss} |")
        first_fail = next((x for x in r["runs"] if not all(x["stages"][s]["keeps_up"] for s in st)), None)
        if first_fail is not None:
            lines += ["", f"Median latency each stage adds over its input at {first_fail['rate_hz']:.0f} Hz (the first rate "
                      "where a stage fails): " + ", ".join(f"{s} {first_fail['stages'][s]['added_median_ms']:.1f} ms" for s in st) + "."]
        lines += ["", f"Limiting stage: **{r['limiting_stage']}**; the pipeline keeps up to {r['pipeline_max_rate_hz']:g} Hz. "
                  f"Every node under 200 MB RSS: **{'yes' if r['rss_under_200MB'] else 'no'}**."]
        return lines
    if key == "batch":
        return [f"Rows: `{r['csv']}` ({r['full_jobs']} rows, {r['csv_columns']} columns; levels {r['levels']}, "
                f"reasons {r['reasons']}). Rows of 1 and 2 processes equal: **{r['rows_equal_1_vs_2']}**. "
                f"Median single grasp in the batch: {r['grasp_ms_median_1proc']:.1f} ms. "
                "Command line: `handgrasp batch --polyhedra 1000 --processes 2 -o out/batch.csv`."]
    return []


if __name__ == "__main__":
    sys.exit(main())
