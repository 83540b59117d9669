"""Read a saved ``.rrd`` back (Rerun 0.41: only through its catalog server).

The recipe (DESIGN.md, "The platform, as measured here"): start
``rr.server.Server(host="127.0.0.1", datasets={name: folder})`` on a folder holding the
recording, ``client = srv.client()``, ``ds = client.get_dataset(name)``, then
``ds.filter_contents([...]).reader(index="time").to_pandas()``; keep ``srv``, ``client``
and ``ds`` referenced until the frame is materialised. The server does not follow symbolic
links, so the file is hard-linked (or copied) into a private temporary folder first.

The frame has one row per logged time (``time``: datetime64[ns] for a timestamp timeline,
timedelta64[ns] for a duration one) and a column per ``<entity>:<Archetype>:<field>``,
e.g. ``/hand/fingertips:Points3D:positions``; a cell is None where the entity was not logged
at that time (no latest-at filling). Static data (meshes) repeat in every row.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np


def read_rrd(path: str | Path, contents: Sequence[str] = ("/**",), index: str | None = "time"):
    """The recording at ``path`` as a pandas DataFrame (see the module docstring)."""
    from handgrasp_ros.viz.rerun_sdk import rr

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no recording at {path}")
    with tempfile.TemporaryDirectory(prefix="rrd_read_") as tmp:
        dst = Path(tmp) / "recording.rrd"
        try:
            os.link(path, dst)
        except OSError:
            shutil.copyfile(path, dst)
        srv = rr.server.Server(host="127.0.0.1", datasets={"recording": tmp})
        try:
            client = srv.client()
            ds = client.get_dataset("recording")
            df = ds.filter_contents(list(contents)).reader(index=index).to_pandas()
            del ds, client
        finally:
            shutdown = getattr(srv, "shutdown", None)
            if callable(shutdown):
                shutdown()
            del srv
    if index is not None and index in df.columns:
        df = df.sort_values(index, kind="stable").reset_index(drop=True)
    return df


def column_name(entity: str, archetype: str, field: str) -> str:
    """The DataFrame column of an entity component: ``/<entity>:<Archetype>:<field>``."""
    return f"/{entity.lstrip('/')}:{archetype}:{field}"


def entity_paths(df) -> set[str]:
    """Entity paths present in a frame from :func:`read_rrd` (without the leading slash)."""
    out = set()
    for c in df.columns:
        if c.startswith("/") and ":" in c:
            out.add(c.split(":", 1)[0].lstrip("/"))
    return out


def times_ns(df, index: str = "time") -> np.ndarray:
    """The index column as int64 nanoseconds (timestamp or duration timeline)."""
    return df[index].to_numpy().astype("int64")


def rows(df, entity: str, archetype: str, field: str, index: str = "time") -> list[tuple[int, np.ndarray]]:
    """(time in ns, value as a float64 array) for every row where that component was logged.

    A batch of vectors becomes a (n, d) array, a scalar a (1,) array; an empty batch (a
    clear) gives an array of length 0.
    """
    col = column_name(entity, archetype, field)
    if col not in df.columns:
        return []
    t = times_ns(df, index)
    out = []
    for ti, v in zip(t, df[col].to_numpy()):
        if v is None:
            continue
        if isinstance(v, float) and np.isnan(v):
            continue
        items = list(v)
        if items and isinstance(items[0], (np.ndarray, list)):
            arr = np.array([np.asarray(x, dtype=float) for x in items], dtype=float)
        else:
            arr = np.asarray(items, dtype=float)
        out.append((int(ti), arr))
    return out


def text_rows(df, entity: str, archetype: str = "TextDocument", field: str = "text",
              index: str = "time") -> list[tuple[int, str]]:
    """(time in ns, text) for every row where a text component was logged."""
    col = column_name(entity, archetype, field)
    if col not in df.columns:
        return []
    out = []
    for ti, v in zip(times_ns(df, index), df[col].to_numpy()):
        if v is not None and len(v):
            out.append((int(ti), str(v[0])))
    return out


__all__ = ["column_name", "entity_paths", "read_rrd", "rows", "text_rows", "times_ns"]
