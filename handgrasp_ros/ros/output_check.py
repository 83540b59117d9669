"""The one check that no node publishes a non-finite number as a measurement (issue 18).

Every float a node publishes is finite, except where the API documents a non-finite value:
:data:`NON_FINITE_ALLOWED` maps such a topic to its meaning (the only place to change when
that meaning changes). :func:`non_finite_fields` walks any ROS message (nested messages,
sequences, arrays, and the float fields of a PointCloud2's ``data``) and names the fields
that hold NaN or inf; a node refuses to publish such a message (logged once, counted) rather
than send it.
"""

from __future__ import annotations

import array
import math
from typing import Any

import numpy as np

from handgrasp_ros import topics
from handgrasp_ros.point_cloud import FLOAT_TYPES, field_dtype

#: Topics on which a non-finite value is documented, with its meaning.
NON_FINITE_ALLOWED: dict[str, str] = {
    topics.CABLE_TENSION: "NaN = the object cannot be held (no finite least cable tension)",
}


def _cloud_non_finite(msg: Any, path: str) -> list[str]:
    out = []
    n = int(msg.width) * int(msg.height)
    step = int(msg.point_step)
    if n == 0 or step == 0 or len(msg.data) < n * step:
        return out
    raw = np.frombuffer(bytes(msg.data[:n * step]), dtype=np.uint8).reshape(n, step)
    for f in msg.fields:
        if int(f.datatype) not in FLOAT_TYPES:
            continue
        dt = field_dtype(f.datatype, bool(msg.is_bigendian))
        if f.offset + dt.itemsize > step:
            continue
        vals = raw[:, f.offset:f.offset + dt.itemsize].copy().view(dt).ravel()
        if not np.all(np.isfinite(vals)):
            out.append(f"{path}data[{f.name}]")
    return out


def non_finite_fields(msg: Any, path: str = "") -> list[str]:
    """The dotted names of the fields of ``msg`` holding NaN or inf (empty: all finite)."""
    if isinstance(msg, float):
        return [] if math.isfinite(msg) else [path.rstrip(".") or "data"]
    if not hasattr(msg, "get_fields_and_field_types"):
        return []
    out: list[str] = []
    if type(msg).__name__ == "PointCloud2":
        out += _cloud_non_finite(msg, path)
    for name in msg.get_fields_and_field_types():
        v = getattr(msg, name)
        if isinstance(v, float):
            if not math.isfinite(v):
                out.append(path + name)
        elif isinstance(v, np.ndarray):
            if v.dtype.kind == "f" and not np.all(np.isfinite(v)):
                out.append(path + name)
        elif isinstance(v, array.array):
            if v.typecode in "fd" and len(v) and not np.all(np.isfinite(np.frombuffer(v, dtype=v.typecode))):
                out.append(path + name)
        elif isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                out += non_finite_fields(x, f"{path}{name}[{i}].")
        elif hasattr(v, "get_fields_and_field_types"):
            out += non_finite_fields(v, f"{path}{name}.")
    return out


def refuse_reason(topic: str, msg: Any) -> str | None:
    """Why ``msg`` must not be published on ``topic`` (a non-finite value the API does not
    document there), or None when it may be published."""
    if topic in NON_FINITE_ALLOWED:
        return None
    bad = non_finite_fields(msg)
    if not bad:
        return None
    more = f" and {len(bad) - 3} more" if len(bad) > 3 else ""
    return f"{topic}: non-finite {', '.join(bad[:3])}{more}"
