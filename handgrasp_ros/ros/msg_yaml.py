"""ROS messages <-> plain dicts in the field layout ``ros2 topic pub`` accepts.

``rosidl_runtime_py`` (``set_message_fields``, ``message_to_ordereddict``) is not among
the wheels; this is the same mapping in a few lines, driven by each message class's
``get_fields_and_field_types()``.
"""

from __future__ import annotations

import array
from collections.abc import Mapping
from typing import Any

import numpy as np

_BYTE_TYPES = ("octet", "byte")


def _is_sequence(ftype: str) -> bool:
    return ftype.startswith("sequence<") or ftype.endswith("]")


def _element_type(ftype: str) -> str:
    if ftype.startswith("sequence<"):
        inner = ftype[len("sequence<"):-1]
        return inner.split(",")[0]
    return ftype[: ftype.index("[")]


def _is_primitive(ftype: str) -> bool:
    return "/" not in ftype


def message_from_dict(cls: type, data: Mapping[str, Any] | None) -> Any:
    """Build a message of class ``cls`` from a dict; unknown fields raise ValueError naming them."""
    msg = cls()
    if data is None:
        return msg
    if not isinstance(data, Mapping):
        raise ValueError(f"{cls.__name__}: expected a mapping of fields, got {type(data).__name__}")
    fields = msg.get_fields_and_field_types()
    for name, value in data.items():
        if name not in fields:
            raise ValueError(f"{cls.__name__} has no field '{name}' (fields: {', '.join(fields)})")
        ftype = fields[name]
        if _is_sequence(ftype) and not _is_primitive(_element_type(ftype)):
            sub = _class_of(_element_type(ftype))
            setattr(msg, name, [message_from_dict(sub, v) for v in value])
        elif not _is_sequence(ftype) and not _is_primitive(ftype):
            setattr(msg, name, message_from_dict(type(getattr(msg, name)), value))
        elif _is_sequence(ftype) and _element_type(ftype) in ("uint8", "char", "octet") and isinstance(value, (bytes, str)):
            setattr(msg, name, bytes(value, "latin-1") if isinstance(value, str) else value)
        elif ftype in _BYTE_TYPES and isinstance(value, int):
            setattr(msg, name, bytes([value]))
        else:
            setattr(msg, name, value)
    return msg


def message_to_dict(msg: Any) -> dict[str, Any]:
    """A message as nested dicts/lists of plain Python values (the inverse of :func:`message_from_dict`)."""
    out: dict[str, Any] = {}
    for name, ftype in msg.get_fields_and_field_types().items():
        v = getattr(msg, name)
        # A single byte (e.g. DiagnosticStatus.level) as the integer `ros2 topic pub` takes.
        out[name] = v[0] if ftype in _BYTE_TYPES and isinstance(v, (bytes, bytearray)) and len(v) == 1 else _plain(v)
    return out


def _plain(v: Any) -> Any:
    if hasattr(v, "get_fields_and_field_types"):
        return message_to_dict(v)
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, (array.array, np.ndarray)):
        return [x.item() if hasattr(x, "item") else x for x in v]
    if isinstance(v, (bytes, bytearray)):
        return list(v)
    if isinstance(v, np.generic):
        return v.item()
    return v


def _class_of(type_name: str) -> type:
    import importlib

    pkg, name = type_name.split("/")[0], type_name.split("/")[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), name)
