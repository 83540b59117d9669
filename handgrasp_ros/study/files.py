"""A study folder's files: their names, and the chunk files (one per task) the run writes and
the report assembles (:mod:`~handgrasp_ros.study.run`, :mod:`~handgrasp_ros.study.report`)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

CHUNK_DIR = "chunks"
MANIFEST = "study.json"
DATASET = "grasps.parquet"
CARD = "dataset.json"
SUMMARY = "summary.csv"
FIGURE = "study.png"


def chunk_path(out_dir: Path, index: int) -> Path:
    """The chunk file of task ``index`` in the study folder ``out_dir``."""
    return out_dir / CHUNK_DIR / f"task-{index:05d}.parquet"


def write_chunk(out_dir: Path, index: int, rows: list[dict[str, Any]]) -> Path:
    """Write one task's rows atomically (a temporary file renamed into place)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from handgrasp_ros.study.columns import arrow_schema

    path = chunk_path(out_dir, index)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    table = pa.Table.from_pylist(rows, schema=arrow_schema())
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return path
