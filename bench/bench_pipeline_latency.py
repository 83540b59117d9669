"""ROS pipeline latency: wrist angle published at t0 -> the verdict for it received, across processes.

cable_node -> contact_node -> grasp_node, kinematics_node alongside (colcon build, one process
each, the package's config files: the cup-sized cylinder, gravity [0, -1, 0]). The driver
publishes distinct wrist angles at 100 Hz and 500 Hz, a triangle sweep open -> closed -> open
every 2 s (so fingers close, touch, hold and open again), and matches each verdict to its input
through the stamps (see :mod:`bench.pipeline_common`). Reports per rate the median, p99 and max
latency to the verdict (and to the intermediate stages), and the inputs without a verdict
(dropped). Target: median <= 5 ms at 100 Hz, nothing dropped.

``python -m bench.bench_pipeline_latency [--quick]``; :func:`run` returns a dict.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bench.pipeline_common import Pipeline, build, stage_counts  # noqa: E402


def run(quick: bool = False, install: Path | None = None, rates=(100.0, 500.0), seconds: float | None = None) -> dict:
    seconds = seconds or (3.0 if quick else 6.0)
    with tempfile.TemporaryDirectory() as d:
        install = install or build(Path(d))
        pipe = Pipeline(install)
        try:
            pipe.wait_ready()
            rows = []
            for rate in rates:
                r = pipe.drive(rate, seconds)
                st = stage_counts(r)
                rows.append({"rate_hz": rate, "inputs": r.n, "seconds": seconds,
                             "verdicts": st["grasp_node"]["out"],
                             "dropped": r.n - st["grasp_node"]["out"],
                             "median_ms": st["grasp_node"]["latency_ms_median"],
                             "p99_ms": st["grasp_node"]["latency_ms_p99"],
                             "max_ms": st["grasp_node"]["latency_ms_max"],
                             "stages": st, "send_late_ms_p99": r.send_late_ms_p99})
        finally:
            codes = pipe.close()
    return {"runs": rows, "exit_codes": codes,
            "target_met_100hz": bool(rows[0]["median_ms"] <= 5.0 and rows[0]["dropped"] == 0)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    r = run(quick=ap.parse_args().quick)
    print(f"{'rate':>6} {'inputs':>7} {'verdicts':>9} {'dropped':>8} {'median ms':>10} {'p99 ms':>8} {'max ms':>8}"
          f"   median ms to: hand js / grasp js / fingertips")
    for x in r["runs"]:
        s = x["stages"]
        print(f"{x['rate_hz']:6.0f} {x['inputs']:7d} {x['verdicts']:9d} {x['dropped']:8d} {x['median_ms']:10.2f} "
              f"{x['p99_ms']:8.2f} {x['max_ms']:8.2f}   {s['cable_node']['latency_ms_median']:.2f} / "
              f"{s['contact_node']['latency_ms_median']:.2f} / {s['kinematics_node']['latency_ms_median']:.2f}")
    print(json.dumps({"exit_codes": r["exit_codes"], "target_met_100hz": r["target_met_100hz"]}))


if __name__ == "__main__":
    main()
