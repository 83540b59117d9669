"""Rerun's file sink alone: resident memory against chunks logged, with and without the .rrd footer.

The minimal reproducer of rerun_node's growth (issue 20 item 2): one ``rr.RecordingStream``
saving to a file, ``send_columns`` of 25-row scalar chunks on 20 entities (what
:meth:`~handgrasp_ros.viz.rerun_log.GraspRecorder.flush_hand` sends every 0.1 s in rerun_node),
flushed every 500 rounds. With ``write_footer=True`` (Rerun's default) the sink keeps the
footer's manifest entry of every chunk in memory until the file is closed, so RSS grows with the
number of chunks; with ``write_footer=False`` it stays flat after a warm-up. Each variant runs
in its own process (both at once, so they share the machine's load).

Reports per variant: RSS after the warm-up (the first 10 % of the chunks), at the end, and the
growth per 100,000 chunks between them.

``python -m bench.bench_rerun_memory [--chunks 300000]``; :func:`run` returns a dict.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ENTITIES = 20
ROWS = 25

_CHILD = """
import json, sys
import numpy as np
import rerun as rr

path, footer, rounds, entities, rows = sys.argv[1], sys.argv[2] == "1", int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])

def rss_MB():
    with open("/proc/self/status") as fh:
        return next(int(l.split()[1]) for l in fh if l.startswith("VmRSS:")) / 1024

rec = rr.RecordingStream("bench_rerun_memory")
rec.save(path, write_footer=footer)
t = np.arange(rows, dtype=np.int64)
marks = []
for i in range(rounds):
    index = [rr.TimeColumn("time", timestamp=(t + i * rows).astype("datetime64[ns]"))]
    for e in range(entities):
        rec.send_columns(f"hand/link{e}", indexes=index, columns=rr.Scalars.columns(scalars=np.random.rand(rows)))
    if i % 500 == 0 or i == rounds - 1:
        rec.flush()
        marks.append(((i + 1) * entities, rss_MB()))
rec.disconnect()
print(json.dumps(marks))
"""


def run(chunks: int = 300_000) -> dict:
    """Both variants side by side; per variant RSS (MB) after warm-up, at the end, growth per 100k chunks."""
    rounds = max(1000, chunks // ENTITIES)
    with tempfile.TemporaryDirectory() as d:
        procs = {footer: subprocess.Popen([sys.executable, "-c", _CHILD, str(Path(d) / f"footer_{footer}.rrd"),
                                           "1" if footer else "0", str(rounds), str(ENTITIES), str(ROWS)],
                                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
                 for footer in (True, False)}
        load_start = os.getloadavg()
        out = {footer: json.loads(p.communicate(timeout=3600)[0]) for footer, p in procs.items()}
        load_end = os.getloadavg()
    res: dict = {"chunks": rounds * ENTITIES, "loadavg_start": load_start, "loadavg_end": load_end}
    for footer, marks in out.items():
        warm = next(m for m in marks if m[0] >= 0.1 * rounds * ENTITIES)
        end = marks[-1]
        res["with_footer" if footer else "without_footer"] = {
            "rss_after_warm_up_MB": warm[1], "rss_end_MB": end[1],
            "growth_MB_per_100k_chunks": (end[1] - warm[1]) / (end[0] - warm[0]) * 1e5, "series": marks}
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--chunks", type=int, default=300_000)
    a = ap.parse_args()
    res = run(a.chunks)
    print(f"Rerun file sink, {res['chunks']} chunks, load {res['loadavg_start'][0]:.2f} -> {res['loadavg_end'][0]:.2f}")
    for k in ("with_footer", "without_footer"):
        m = res[k]
        print(f"{k:>15}: RSS {m['rss_after_warm_up_MB']:.1f} MB after warm-up -> {m['rss_end_MB']:.1f} MB, "
              f"{m['growth_MB_per_100k_chunks']:+.1f} MB per 100,000 chunks")


if __name__ == "__main__":
    main()
