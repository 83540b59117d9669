"""Soak: the pipeline with rerun_node recording, at 100 Hz input for ``--minutes`` (10): memory and lag.

cable_node -> contact_node -> grasp_node, kinematics_node alongside (the harness of
:mod:`bench.pipeline_common`: colcon build, one process each, the package's config files) and
rerun_node saving a recording, all driven with distinct wrist angles at ``--rate`` Hz (a
triangle sweep open -> closed -> open every 2 s). Every ``--sample`` seconds each node's
resident memory (RSS, summed over its process session; and its anonymous part, which excludes
the shared libraries the page cache maps in) is read from /proc.

Reports per node: RSS at the start of the drive and at the end, the growth, and the growth over
the second half of the run (start-up allocations, allocator arenas and caches filling up are
over by then: a leak keeps growing there); the verdict lag (wrist angle published -> its
verdict received, ms) percentiles; the fraction of inputs that got a verdict; the recording's
size. Target: growth < 1 MB for every node.

``--compare-footer`` runs a second rerun_node alongside (node name ``rerun_node_footer``,
``rrd_footer:=true``, its own file): the same input, with and without Rerun's in-memory chunk
manifest, side by side under the same load. ``--compare-allocator`` runs one (node name
``rerun_node_purge1000``) with Rerun's allocator at its own default, ``MIMALLOC_PURGE_DELAY=1000``
(rerun_node sets 0: :mod:`handgrasp_ros.viz.rerun_sdk`).

Growth is given from the drive's start and also after its first minute (``growth_after_1_min_MB``:
the working set of every code path is allocated by then; a leak keeps growing after it).

``python -m bench.bench_soak [--minutes 10] [--rate 100] [--sample 10] [--compare-footer] [--compare-allocator]
[--json out.json]``;
:func:`run` returns a dict. Set ROS_DOMAIN_ID to a domain of your own.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bench.pipeline_common import NODES, Pipeline, build, proc_sample, stage_counts  # noqa: E402

MB = 1e6


class _Sampler(threading.Thread):
    """RSS / anonymous RSS of each node's session every ``period`` s, (t since start, rss, anon) bytes."""

    def __init__(self, procs: dict, period: float) -> None:
        super().__init__(daemon=True)
        self.procs, self.period = procs, period
        self.series: dict[str, list[tuple[float, int, int]]] = {n: [] for n in procs}
        self.stop = threading.Event()
        self.t0 = time.monotonic()

    def sample(self) -> None:
        t = time.monotonic() - self.t0
        for n, p in self.procs.items():
            s = proc_sample(p.proc.pid)
            self.series[n].append((t, s["rss"], s["anon"]))

    def run(self) -> None:
        while not self.stop.wait(self.period):
            self.sample()


def _slope_kB_per_min(t: np.ndarray, rss: np.ndarray, samples: np.ndarray) -> float:
    """Least-squares slope of RSS (B) over time (s) on the selected samples, kB/min."""
    return np.polyfit(t[samples], rss[samples], 1)[0] * 60 / 1e3 if samples.sum() >= 3 else math.nan


def _growth(series: list[tuple[float, int, int]]) -> dict:
    t = np.array([x[0] for x in series])
    rss = np.array([x[1] for x in series], dtype=float)
    anon = np.array([x[2] for x in series], dtype=float)
    half = t >= t[0] + (t[-1] - t[0]) / 2
    after = t >= t[0] + 60.0
    return {"rss_start_MB": rss[0] / MB, "rss_end_MB": rss[-1] / MB, "growth_MB": (rss[-1] - rss[0]) / MB,
            "anon_growth_MB": (anon[-1] - anon[0]) / MB,
            "growth_after_1_min_MB": (rss[-1] - rss[after][0]) / MB if after.any() else math.nan,
            # a least-squares slope: rerun_node's RSS swings +-1.5 MB as its allocator returns and
            # takes back pages, so two samples' difference can land anywhere in that swing
            "slope_after_1_min_kB_per_min": _slope_kB_per_min(t, rss, after),
            "growth_second_half_MB": (rss[-1] - rss[half][0]) / MB,
            "slope_second_half_kB_per_min": _slope_kB_per_min(t, rss, half), "rss_peak_MB": rss.max() / MB}


def _start_rerun_node(install: Path, rrd: Path, name: str = "rerun_node", *params: str, env: dict | None = None):
    """rerun_node saving ``rrd``, as node ``name`` (a second one is renamed), with ``params``
    (name:=value) and ``env`` added to its environment."""
    from tests.integration.ros_harness import NodeProcess, install_env

    exe = install / "handgrasp_ros" / "lib" / "handgrasp_ros" / "rerun_node"
    args = [str(exe), "--ros-args", "-r", f"__node:={name}"]
    for p in (f"save:={rrd}", *params):
        args += ["-p", p]
    return NodeProcess(name, args, {**install_env(install), **(env or {})},
                       install.parent / f"{name}-{time.monotonic_ns()}.log")


def run(minutes: float = 10.0, rate_hz: float = 100.0, sample_s: float = 10.0, install: Path | None = None,
        rerun: bool = True, compare_footer: bool = False, compare_allocator: bool = False) -> dict:

    seconds = minutes * 60.0
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        install = install or build(tmp / "ws")
        pipe = Pipeline(install, NODES)
        rrd, rrd_footer, rrd_purge = tmp / "soak.rrd", tmp / "soak_footer.rrd", tmp / "soak_purge1000.rrd"
        procs = dict(pipe.procs)
        try:
            if rerun:
                procs["rerun_node"] = _start_rerun_node(install, rrd).wait_started()
                if compare_footer:
                    procs["rerun_node_footer"] = _start_rerun_node(
                        install, rrd_footer, "rerun_node_footer", "rrd_footer:=true").wait_started()
                if compare_allocator:
                    procs["rerun_node_purge1000"] = _start_rerun_node(
                        install, rrd_purge, "rerun_node_purge1000", env={"MIMALLOC_PURGE_DELAY": "1000"}).wait_started()
            pipe.wait_ready()
            time.sleep(1.0)
            load_start = os.getloadavg()
            sampler = _Sampler(procs, sample_s)
            sampler.sample()
            sampler.start()
            r = pipe.drive(rate_hz, seconds, settle_s=3.0)
            sampler.stop.set()
            sampler.join()
            sampler.sample()
            load_end = os.getloadavg()
            alive = {n: p.alive() for n, p in procs.items()}
        finally:
            rerun_codes = {n: p.stop(60) for n, p in procs.items() if n.startswith("rerun_node")}
            codes = pipe.close()
        rrd_MB = rrd.stat().st_size / MB if rrd.exists() else 0.0
        rrd_footer_MB = rrd_footer.stat().st_size / MB if rrd_footer.exists() else None
    lag = r.latency_ms("/grasp/verdict")
    got = lag[np.isfinite(lag)]
    pct = {f"p{q}": float(np.percentile(got, q)) if got.size else math.nan for q in (50, 90, 99, 99.9)}
    st = stage_counts(r)
    return {
        "minutes": minutes, "rate_hz": rate_hz, "inputs": r.n, "rerun_node": rerun,
        "memory": {n: _growth(s) for n, s in sampler.series.items()},
        "rss_series_MB": {n: [(round(t, 1), round(rss / MB, 2)) for t, rss, _ in s] for n, s in sampler.series.items()},
        "verdict_lag_ms": {**pct, "max": float(got.max()) if got.size else math.nan},
        "fraction_with_verdict": got.size / r.n,
        "stages": {k: {"in": v["in"], "out": v["out"]} for k, v in st.items()},
        "recording_MB": rrd_MB, "recording_with_footer_MB": rrd_footer_MB, "alive_at_end": alive,
        "exit_codes": {**codes, **rerun_codes},
        "loadavg_start": load_start, "loadavg_end": load_end, "send_late_ms_p99": r.send_late_ms_p99,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=100.0, help="input rate, Hz")
    ap.add_argument("--sample", type=float, default=10.0, help="seconds between memory samples")
    ap.add_argument("--no-rerun", action="store_true", help="without rerun_node")
    ap.add_argument("--compare-footer", action="store_true",
                    help="a second rerun_node with rrd_footer:=true alongside (rerun_node_footer)")
    ap.add_argument("--compare-allocator", action="store_true",
                    help="a second rerun_node with Rerun's default MIMALLOC_PURGE_DELAY=1000 alongside")
    ap.add_argument("--json", type=Path, help="also write the result here")
    a = ap.parse_args()
    res = run(a.minutes, a.rate, a.sample, rerun=not a.no_rerun, compare_footer=a.compare_footer,
              compare_allocator=a.compare_allocator)
    print(f"soak: {res['minutes']:g} min at {res['rate_hz']:g} Hz, {res['inputs']} inputs, "
          f"load {res['loadavg_start'][0]:.2f} -> {res['loadavg_end'][0]:.2f}")
    print(f"{'node':>20} {'RSS start MB':>13} {'RSS end MB':>11} {'growth MB':>10} {'anon growth':>12} "
          f"{'after 1 min':>12} {'kB/min after':>13} {'2nd half MB':>12} {'kB/min 2nd half':>16}")
    for n, m in res["memory"].items():
        print(f"{n:>20} {m['rss_start_MB']:13.1f} {m['rss_end_MB']:11.1f} {m['growth_MB']:10.2f} "
              f"{m['anon_growth_MB']:12.2f} {m['growth_after_1_min_MB']:12.2f} {m['slope_after_1_min_kB_per_min']:13.1f} "
              f"{m['growth_second_half_MB']:12.2f} "
              f"{m['slope_second_half_kB_per_min']:16.1f}")
    lag = res["verdict_lag_ms"]
    print(f"verdict lag ms: p50 {lag['p50']:.1f}, p90 {lag['p90']:.1f}, p99 {lag['p99']:.1f}, "
          f"p99.9 {lag['p99.9']:.1f}, max {lag['max']:.1f}; "
          f"inputs with a verdict {100 * res['fraction_with_verdict']:.2f} %")
    print("stages (in/out): " + ", ".join(f"{k} {v['in']}/{v['out']}" for k, v in res["stages"].items()))
    footer = res["recording_with_footer_MB"]
    print(f"recording {res['recording_MB']:.1f} MB" + (f" (with footer {footer:.1f} MB)" if footer else "")
          + f"; alive at the end {res['alive_at_end']}; "
          f"exit codes {res['exit_codes']}")
    if a.json:
        a.json.write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
