"""Pipeline lag and the fraction of inputs that got a verdict, with and without rerun_node (issue 18).

cable_node -> contact_node -> grasp_node with kinematics_node alongside (colcon build, one
process each, the package's config files), driven by distinct wrist angles at 100, 300 and
500 Hz (see :mod:`bench.pipeline_common`); once alone and once with rerun_node recording every
topic to an .rrd, side by side in one run. Per rate: lag wrist angle -> verdict (median, p99,
max, ms), the fraction of inputs with a verdict, and rerun_node's CPU and RSS (start -> end
of the run, MB). The stages keep the newest inputs (bounded queues, see
``handgrasp_ros/nodes/qos.py``): above what a stage can process the fraction drops while the
lag stays bounded. The machine load (``os.getloadavg``) is printed with every row: timings on
a shared machine are only comparable within one run.

``python -m bench.bench_lag [--seconds 4] [--rates 100,300,500]``; :func:`run` returns a dict.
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

from bench.pipeline_common import Pipeline, build, proc_sample, stage_counts  # noqa: E402
from tests.integration.ros_harness import NodeProcess, install_env  # noqa: E402


def _one(install: Path, rates, seconds: float, rerun: bool, tmp: Path) -> list[dict]:
    rr = None
    if rerun:
        rr = NodeProcess.start(install, "rerun_node", install_env(install), [f"save:={tmp / 'lag.rrd'}"])
        rr.wait_started()
    pipe = Pipeline(install)
    rows = []
    try:
        pipe.wait_ready()
        for rate in rates:
            load = os.getloadavg()[0]
            a = proc_sample(rr.proc.pid) if rr else None
            t0 = time.monotonic()
            r = pipe.drive(rate, seconds)
            b = proc_sample(rr.proc.pid) if rr else None
            st = stage_counts(r)["grasp_node"]
            row = {"rerun_node": rerun, "rate_hz": rate, "inputs": r.n, "verdicts": st["out"],
                   "fraction": st["out"] / r.n, "median_ms": st["latency_ms_median"], "p99_ms": st["latency_ms_p99"],
                   "max_ms": st["latency_ms_max"], "load_1min": load}
            if rr:
                wall = time.monotonic() - t0
                row.update(rerun_cpu_percent=100.0 * (b["cpu_s"] - a["cpu_s"]) / wall,
                           rerun_rss_MB_start=a["rss"] / 1e6, rerun_rss_MB_end=b["rss"] / 1e6)
            rows.append(row)
    finally:
        pipe.close()
        if rr:
            rr.stop(timeout=30)
    return rows


def run(rates=(100.0, 300.0, 500.0), seconds: float = 4.0, install: Path | None = None) -> dict:
    with tempfile.TemporaryDirectory() as d:
        install = install or build(Path(d) / "ws")
        rows = _one(install, rates, seconds, False, Path(d)) + _one(install, rates, seconds, True, Path(d))
    return {"runs": rows, "cores": os.cpu_count()}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--rates", default="100,300,500")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    r = run(tuple(float(x) for x in a.rates.split(",")), a.seconds)
    if a.json:
        print(json.dumps(r, indent=1))
        return
    print(f"{'rerun':>5} {'rate':>5} {'inputs':>6} {'verdict %':>9} {'median ms':>9} {'p99 ms':>8} {'max ms':>8} "
          f"{'load':>5}  rerun_node cpu % / RSS MB start -> end")
    for x in r["runs"]:
        extra = (f"  {x['rerun_cpu_percent']:5.1f} / {x['rerun_rss_MB_start']:.1f} -> {x['rerun_rss_MB_end']:.1f}"
                 if x["rerun_node"] else "")
        print(f"{'yes' if x['rerun_node'] else 'no':>5} {x['rate_hz']:5.0f} {x['inputs']:6d} {100 * x['fraction']:9.1f} "
              f"{x['median_ms']:9.2f} {x['p99_ms']:8.2f} {x['max_ms']:8.2f} {x['load_1min']:5.1f}{extra}")


if __name__ == "__main__":
    main()
