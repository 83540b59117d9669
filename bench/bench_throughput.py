"""Pipeline throughput: the highest input rate at which every stage keeps up; CPU and RSS per node.

The pipeline of :mod:`bench.pipeline_common` (cable_node -> contact_node -> grasp_node,
kinematics_node on both joint-state topics) is driven at a ladder of wrist-angle rates. Per
stage and rate: inputs that reached it, outputs for them (matched by stamp), dropped, latency
from the wrist-angle publish. A stage *keeps up* at a rate when it drops nothing and its p99
latency stays under ``KEEP_UP_P99_MS`` (a backlog that only grows would pass the first test
on a short run). The stage's highest such rate is its throughput. Latencies are cumulative (a stage behind a
slow one inherits its delay), so the limiting stage is, at the first rate where some stage
fails, the one that adds the most median latency over its input (``added_median_ms``). CPU % (utime + stime over the run's wall time, 100 % = one core) and
RSS come from ``/proc/<pid>/stat`` and ``/proc/<pid>/status`` of each node's process session;
the driver (this process, which also receives every output) is listed too.

``python -m bench.bench_throughput [--quick]``; :func:`run` returns a dict.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bench.pipeline_common import NODES, Pipeline, build, stage_counts  # noqa: E402

KEEP_UP_P99_MS = 50.0
STAGES = ("cable_node", "contact_node", "grasp_node", "kinematics_node")
#: The stage whose output each stage consumes (latencies are measured from the wrist-angle publish).
UPSTREAM = {"cable_node": None, "contact_node": "cable_node", "grasp_node": "contact_node", "kinematics_node": "cable_node"}


def run(quick: bool = False, install: Path | None = None, rates=None, seconds: float | None = None) -> dict:
    rates = rates or ((50.0, 100.0, 200.0, 500.0) if quick else (50.0, 100.0, 200.0, 300.0, 500.0, 1000.0))
    seconds = seconds or (2.0 if quick else 3.0)
    with tempfile.TemporaryDirectory() as d:
        install = install or build(Path(d))
        pipe = Pipeline(install)
        try:
            pipe.wait_ready()
            runs = []
            for rate in rates:
                r = pipe.drive(rate, seconds)
                st = stage_counts(r)
                for s in STAGES:
                    st[s]["keeps_up"] = bool(st[s]["dropped"] == 0 and st[s]["latency_ms_p99"] <= KEEP_UP_P99_MS)
                    up = UPSTREAM[s]
                    st[s]["added_median_ms"] = st[s]["latency_ms_median"] - (st[up]["latency_ms_median"] if up else 0.0)
                runs.append({"rate_hz": rate, "inputs": r.n, "stages": st, "usage": r.usage,
                             "send_late_ms_p99": r.send_late_ms_p99})
        finally:
            pipe.close()
    best = {}
    for s in STAGES:
        ok = [x["rate_hz"] for x in runs if x["stages"][s]["keeps_up"]]
        # the highest rate below which it never failed
        top = 0.0
        for x in runs:
            if not x["stages"][s]["keeps_up"]:
                break
            top = x["rate_hz"]
        best[s] = {"max_rate_hz": top, "any_rate_ok": ok}
    # A stage behind another inherits its delay, so "keeps up" fails downstream too: the limiting
    # stage is, at the first rate where some stage fails, the one that adds the most median latency.
    first_fail = next((x for x in runs if not all(x["stages"][s]["keeps_up"] for s in STAGES)), None)
    if first_fail is None:
        limiting = "none (every stage kept up at every rate)"
    else:
        limiting = max(STAGES, key=lambda s: (first_fail["stages"][s]["dropped"] > 0,
                                              first_fail["stages"][s]["added_median_ms"]))
    pipeline_max = min(b["max_rate_hz"] for b in best.values())
    peak = {k: max(x["usage"][k]["peak_rss_MB"] for x in runs) for k in list(NODES) + ["driver (this process)"]}
    anon = {k: max(x["usage"][k]["anon_MB"] for x in runs) for k in NODES}
    file_ = {k: max(x["usage"][k]["file_MB"] for x in runs) for k in NODES}
    return {"rates_hz": list(rates), "seconds_per_rate": seconds, "keep_up_p99_ms": KEEP_UP_P99_MS, "runs": runs,
            "stage_max_rate_hz": {s: best[s]["max_rate_hz"] for s in STAGES}, "limiting_stage": limiting,
            "pipeline_max_rate_hz": pipeline_max, "peak_rss_MB": peak, "anon_rss_MB": anon, "file_rss_MB": file_,
            "rss_under_200MB": all(v < 200.0 for k, v in peak.items() if k in NODES)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    r = run(quick=ap.parse_args().quick)
    print(f"{'rate':>6} " + " ".join(f"{s:>24}" for s in STAGES))
    for x in r["runs"]:
        print(f"{x['rate_hz']:6.0f} " + " ".join(
            f"{x['stages'][s]['dropped']:>5} drop {x['stages'][s]['latency_ms_p99']:7.1f} ms {'ok' if x['stages'][s]['keeps_up'] else '--':>3}"
            for s in STAGES))
        print("       cpu% " + "  ".join(f"{k} {v['cpu_percent']:.0f}% {v['rss_MB']:.0f} MB" for k, v in x["usage"].items()))
    print(json.dumps({k: r[k] for k in ("stage_max_rate_hz", "limiting_stage", "pipeline_max_rate_hz", "peak_rss_MB")}))


if __name__ == "__main__":
    main()
