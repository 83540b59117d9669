"""A study's outputs from its chunk files: the dataset, its card, the summary table and the figure.

* ``grasps.parquet``: every row, ordered by task then rank;
* ``dataset.json``: the card: every column (meaning, unit, type), the versions, the seeds, the
  settings, the variants and objects, the row count;
* ``summary.csv``: per variant (:func:`summarise`);
* ``study.png``: objects held within the fatigue-free limit per variant, and the best grasp's
  cable tension per object per variant.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from handgrasp_ros.exceptions import StudyError
from handgrasp_ros.resources import installed_versions
from handgrasp_ros.study.columns import COLUMNS
from handgrasp_ros.study.files import CARD, DATASET, FIGURE, SUMMARY, chunk_path

#: The distributions whose versions the dataset card records (what the rows depend on).
VERSIONED: tuple[str, ...] = ("handgrasp_ros", "numpy", "scipy", "pin", "coal", "python-fcl", "trimesh", "osqp",
                              "clarabel", "pyarrow", "ray")
#: Columns of the summary table, with their meaning.
SUMMARY_COLUMNS: tuple[tuple[str, str], ...] = (
    ("variant", "hand variant"),
    ("scale", "overall scale of the base hand"),
    ("mu", "friction coefficient"),
    ("full_fold_excursion_m", "cable excursion of a full fold, m"),
    ("objects", "objects in the study"),
    ("held", "objects whose best grasp holds within the fatigue-free limit"),
    ("median_tension_N", "median cable tension of the held objects' best grasps, N"),
    ("worst_tension_N", "largest cable tension of the held objects' best grasps, N"),
    ("median_hold_probability", "median hold probability of the held objects' best grasps"),
    ("median_wrist_angle_rad", "median wrist flexion the held objects' best grasps need, rad"),
    ("max_wrist_angle_rad", "largest wrist flexion the held objects' best grasps need, rad"),
    ("limit_N", "fatigue-free cable limit, N"),
)


def _median(xs: list[float]) -> float | None:
    return statistics.median(xs) if xs else None


def summarise(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per variant (in order of first appearance), from each pair's best row (rank 0)."""
    best = [r for r in rows if r["rank"] == 0]
    out = []
    for name in dict.fromkeys(r["variant"] for r in best):
        rs = [r for r in best if r["variant"] == name]
        held = [r for r in rs if r["plan_holds"]]
        tens = [r["cable_tension_N"] for r in held if r["cable_tension_N"] is not None]
        hp = [r["hold_probability"] for r in held if r["hold_probability"] is not None]
        wr = [r["wrist_angle_rad"] for r in held if r["wrist_angle_rad"] is not None]
        out.append({
            "variant": name, "scale": rs[0]["scale"], "mu": rs[0]["mu"],
            "full_fold_excursion_m": rs[0]["full_fold_excursion_m"], "objects": len(rs), "held": len(held),
            "median_tension_N": _median(tens), "worst_tension_N": max(tens) if tens else None,
            "median_hold_probability": _median(hp), "median_wrist_angle_rad": _median(wr),
            "max_wrist_angle_rad": max(wr) if wr else None, "limit_N": rs[0]["limit_N"],
        })
    return out


def format_summary(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a plain-text table."""

    def num(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    lines = [f"{'variant':<24} {'scale':>5} {'mu':>4} {'dx/ds m':>7} {'held':>7} {'med T N':>7} {'max T N':>7} "
             f"{'med P':>5} {'med wrist':>9} {'max wrist':>9}"]
    for s in summary:
        lines.append(f"{s['variant']:<24} {s['scale']:>5.2f} {s['mu']:>4.2f} {s['full_fold_excursion_m']:>7.4f} "
                     f"{str(s['held']) + '/' + str(s['objects']):>7} {num(s['median_tension_N'], '7.2f'):>7} "
                     f"{num(s['worst_tension_N'], '7.2f'):>7} {num(s['median_hold_probability'], '5.2f'):>5} "
                     f"{num(s['median_wrist_angle_rad'], '9.3f'):>9} {num(s['max_wrist_angle_rad'], '9.3f'):>9}")
    return "\n".join(lines)


def format_summary_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table (for the README)."""

    def num(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    lines = ["| variant | scale | mu | held (limit) | median T, N | worst T, N | median P(hold) | max wrist, rad |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for s in summary:
        lines.append(f"| {s['variant']} | {s['scale']:.1f} | {s['mu']:.1f} | {s['held']}/{s['objects']} | "
                     f"{num(s['median_tension_N'], '.1f')} | {num(s['worst_tension_N'], '.1f')} | "
                     f"{num(s['median_hold_probability'], '.2f')} | {num(s['max_wrist_angle_rad'], '.2f')} |")
    return "\n".join(lines)


def card(man: Mapping[str, Any], n_rows: int, tasks: Sequence) -> dict[str, Any]:
    """The dataset card (``dataset.json``)."""
    return {
        "name": "handgrasp_ros hand design study",
        "description": "One row per kept grasp candidate of each (hand variant, object) pair, planned by "
                       "handgrasp_ros.planning.plan_grasps; verdict columns named as /grasp/verdict's key-values.",
        "files": {"rows": "grasps.parquet", "chunks": "chunks/task-NNNNN.parquet (one per pair)",
                  "summary": "summary.csv", "figure": "study.png"},
        "frames": "palm frame of the variant's hand (REP 103: x toward the fingertips, y toward the thumb, "
                  "z out of the back of the hand)",
        "rows": n_rows,
        "columns": [{"name": c.name, "type": c.type, "unit": c.unit, "meaning": c.meaning} for c in COLUMNS],
        "summary_columns": [{"name": n, "meaning": m} for n, m in SUMMARY_COLUMNS],
        "study": dict(man),
        "pair_seeds": [{"task": t.index, "variant": t.variant.name, "object": t.object_spec, "seed": t.seed}
                       for t in tasks],
        "versions": installed_versions(VERSIONED),
        "citation": 'Hwang 2025, Wolfram Community, "Helping hand to Africa: prosthetic hand\'s kinetic movement '
                    '& force-closure grasping analysis" (the physics)',
    }


def write_figure(summary: Sequence[Mapping[str, Any]], rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """Left: objects held within the limit per variant; right: best tension per object and variant."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = [s["variant"] for s in summary]
    objects = list(dict.fromkeys(r["object_spec"] for r in rows))
    T = np.full((len(objects), len(names)), np.nan)
    for r in rows:
        if r["rank"] == 0 and r["plan_holds"] and r["cable_tension_N"] is not None:
            T[objects.index(r["object_spec"]), names.index(r["variant"])] = r["cable_tension_N"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(6 + 0.6 * len(names), 1.5 + 0.3 * max(8, len(objects))),
                               gridspec_kw={"width_ratios": [1, 1.6]})
    a.barh(range(len(names)), [s["held"] for s in summary], color="tab:green")
    a.set_yticks(range(len(names)), names)
    a.invert_yaxis()
    a.set_xlim(0, max(1, max(s["objects"] for s in summary)))
    a.set_xlabel("objects held within the fatigue-free limit")
    im = b.imshow(T, aspect="auto", cmap="viridis_r", vmin=0.0, vmax=float(summary[0]["limit_N"]))
    b.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=7)
    b.set_yticks(range(len(objects)), [o.replace("ycb:", "") for o in objects], fontsize=7)
    b.set_title("best grasp's cable tension, N (blank: not held)", fontsize=9)
    fig.colorbar(im, ax=b, fraction=0.05)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_outputs(out_dir: Path, tasks: Sequence, man: Mapping[str, Any], figure: bool = True) -> dict[str, Any]:
    """Assemble the dataset from the chunk files of ``tasks`` and write every output file."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from handgrasp_ros.study.columns import arrow_schema

    tables = []
    for t in tasks:
        p = chunk_path(out_dir, t.index)
        if not p.is_file():
            raise StudyError(f"task {t.index} ({t.variant.name} x {t.object_spec}) has no chunk file {p}")
        tables.append(pq.read_table(p, schema=arrow_schema()))
    table = pa.concat_tables(tables).sort_by([("task", "ascending"), ("rank", "ascending")])
    pq.write_table(table, out_dir / DATASET)
    rows = table.to_pylist()
    summary = summarise(rows)
    (out_dir / CARD).write_text(json.dumps(_clean(card(man, table.num_rows, tasks)), indent=1) + "\n")
    with open(out_dir / SUMMARY, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[n for n, _ in SUMMARY_COLUMNS])
        w.writeheader()
        for s in summary:
            w.writerow({k: "" if v is None else v for k, v in s.items()})
    paths: dict[str, Any] = {"dataset": out_dir / DATASET, "card": out_dir / CARD, "summary": out_dir / SUMMARY,
                             "_rows": table.num_rows, "_summary": summary}
    if figure:
        paths["figure"] = write_figure(summary, rows, out_dir / FIGURE)
    return paths


def _clean(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, Mapping):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


__all__ = ["SUMMARY_COLUMNS", "card", "format_summary", "format_summary_markdown", "summarise", "write_outputs"]
