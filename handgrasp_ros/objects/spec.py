"""The one object loader shared by the ROS nodes and the CLI.

An object *spec* is a flat mapping of parameter names (as ROS parameters or a YAML block):

==================  =====================================================================
key                 meaning
==================  =====================================================================
shape               box | sphere | cylinder | capsule | polyhedron | mesh | ycb (required)
size                [x, y, z] m (box)
radius              m (sphere, cylinder, capsule)
length              m (cylinder; capsule: the cylindrical part, SDF convention)
seed                int (polyhedron, required)
n_points            int >= 4 (polyhedron, default 12)
scale               m, 1 or 3 numbers (polyhedron half-extents, default [0.03, 0.02, 0.02])
mesh_path           mesh file (mesh) or YCB folder (ycb); relative to ``base_dir``
mesh_scale          file units -> m (mesh, default 1; 0.001 for a mm STL)
visual_mesh_path    optional display mesh (mesh), scaled by mesh_scale
mass                kg; 0 or absent = density x volume (ycb: absent = model.urdf mass)
density             kg/m^3, default 1000
position            [x, y, z] m of the object frame origin in the palm frame
orientation_rpy     [r, p, y] rad, URDF convention R = Rz(y) Ry(p) Rx(r)
name                label (default: shape name, file stem or YCB folder name)
==================  =====================================================================

Keys irrelevant to the chosen shape are ignored (a node may declare them all); absent,
``None`` and ``""`` count as not given; an unknown key is an error (it is usually a typo).
For polyhedra ``position`` is the palm-frame position of the centre of mass (the object frame
is centred on the hull).

:func:`parse_object_string` turns CLI strings (``cylinder:radius=0.035,length=0.1``,
``box:size=0.05x0.05x0.08``, ``polyhedron:seed=7``, ``ycb:YcbMasterChefCan``, a mesh path)
into such a mapping, without pose keys (the CLI passes position/rpy separately).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from handgrasp_ros.exceptions import ObjectError
from handgrasp_ros.objects.body import DEFAULT_DENSITY, GraspObject
from handgrasp_ros.objects.mesh_file import MESH_SUFFIXES, load_mesh
from handgrasp_ros.objects.polyhedron import random_polyhedron
from handgrasp_ros.objects.primitives import box, capsule, cylinder, sphere
from handgrasp_ros.objects.ycb import load_ycb
from handgrasp_ros.spatial import rpy_to_matrix

SHAPES = ("box", "sphere", "cylinder", "capsule", "polyhedron", "mesh", "ycb")
SPEC_KEYS = (
    "shape", "size", "radius", "length", "seed", "n_points", "scale", "mesh_path",
    "mesh_scale", "visual_mesh_path", "mass", "density", "position", "orientation_rpy", "name",
)
_POSE_KEYS = ("position", "orientation_rpy")


# ---------------------------------------------------------------------- pose helper
def pose_from_position_rpy(
    position: Sequence[float] = (0.0, 0.0, 0.0), rpy: Sequence[float] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """T_palm_object (4x4) from a position (m) and roll/pitch/yaw (rad), R = Rz(y) Ry(p) Rx(r)."""
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(rpy)
    T[:3, 3] = [float(v) for v in position]
    return T


# ---------------------------------------------------------------------- field readers
def _given(spec: Mapping[str, Any], key: str) -> bool:
    v = spec.get(key)
    return v is not None and not (isinstance(v, str) and v.strip() == "")


def _field_error(key: str, msg: str) -> ObjectError:
    return ObjectError(f"object spec field '{key}': {msg}")


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _number(spec: Mapping[str, Any], key: str, default: float | None = None) -> float:
    if not _given(spec, key):
        if default is None:
            raise _field_error(key, f"required for shape '{spec.get('shape')}'")
        return default
    v = spec[key]
    if not _is_number(v):
        raise _field_error(key, f"must be a number, got {type(v).__name__} {v!r}")
    f = float(v)
    if not math.isfinite(f):
        raise _field_error(key, f"must be finite, got {f}")
    return f


def _integer(spec: Mapping[str, Any], key: str, default: int | None = None) -> int:
    if not _given(spec, key):
        if default is None:
            raise _field_error(key, f"required for shape '{spec.get('shape')}'")
        return default
    v = spec[key]
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        raise _field_error(key, f"must be an integer, got {type(v).__name__} {v!r}")
    return int(v)


def _vector(
    spec: Mapping[str, Any], key: str, default: Sequence[float] | None = None, allow_scalar: bool = False
) -> list[float] | float:
    if not _given(spec, key):
        if default is None:
            raise _field_error(key, f"required for shape '{spec.get('shape')}'")
        return list(default)
    v = spec[key]
    if allow_scalar and _is_number(v):
        f = float(v)
        if not math.isfinite(f):
            raise _field_error(key, f"must be finite, got {f}")
        return f
    if isinstance(v, (str, bytes)) or not hasattr(v, "__len__"):
        raise _field_error(key, f"must be a list of 3 numbers, got {type(v).__name__} {v!r}")
    items = list(v)
    if len(items) != 3 or not all(_is_number(x) for x in items):
        raise _field_error(key, f"must be a list of 3 numbers, got {items!r}")
    out = [float(x) for x in items]
    if not all(math.isfinite(x) for x in out):
        raise _field_error(key, f"must be finite, got {out}")
    return out


def _path(spec: Mapping[str, Any], key: str, base_dir: Path | None, required: bool = True) -> Path | None:
    if not _given(spec, key):
        if required:
            raise _field_error(key, f"required for shape '{spec.get('shape')}'")
        return None
    v = spec[key]
    if not isinstance(v, (str, Path)):
        raise _field_error(key, f"must be a path string, got {type(v).__name__} {v!r}")
    p = Path(v).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    return p


# ---------------------------------------------------------------------- loader
def load_object(spec: Mapping[str, Any], base_dir: Path | None = None) -> GraspObject:
    """A :class:`GraspObject` from a flat spec (see the module docstring), posed in the palm.

    Relative paths are resolved against ``base_dir`` (the current directory when ``None``).
    Raises :class:`ObjectError` naming the field at fault.
    """
    if not isinstance(spec, Mapping):
        raise ObjectError(f"object spec must be a mapping of parameter names, got {type(spec).__name__}")
    unknown = sorted(str(k) for k in spec if k not in SPEC_KEYS)
    if unknown:
        raise ObjectError(
            f"object spec: unknown field(s) {', '.join(repr(k) for k in unknown)} "
            f"(known: {', '.join(SPEC_KEYS)})"
        )
    if not _given(spec, "shape"):
        raise _field_error("shape", f"required (one of {', '.join(SHAPES)})")
    shape = spec["shape"]
    if not isinstance(shape, str) or shape.strip().lower() not in SHAPES:
        raise _field_error("shape", f"unknown shape {shape!r} (one of {', '.join(SHAPES)})")
    shape = shape.strip().lower()

    pose = pose_from_position_rpy(
        _vector(spec, "position", (0.0, 0.0, 0.0)), _vector(spec, "orientation_rpy", (0.0, 0.0, 0.0))
    )
    mass = _number(spec, "mass", 0.0)
    if mass < 0:
        raise _field_error("mass", f"must be >= 0 kg (0 = from density), got {mass}")
    mass_arg = mass if mass > 0 else None
    density = _number(spec, "density", DEFAULT_DENSITY)
    if density <= 0:
        raise _field_error("density", f"must be > 0 kg/m^3, got {density}")
    name = None
    if _given(spec, "name"):
        if not isinstance(spec["name"], str):
            raise _field_error("name", f"must be a string, got {type(spec['name']).__name__}")
        name = spec["name"]
    common = dict(mass=mass_arg, density=density, pose=pose)
    named = {"name": name} if name else {}

    if shape == "box":
        return box(_vector(spec, "size"), **common, **named)
    if shape == "sphere":
        return sphere(_number(spec, "radius"), **common, **named)
    if shape == "cylinder":
        return cylinder(_number(spec, "radius"), _number(spec, "length"), **common, **named)
    if shape == "capsule":
        return capsule(_number(spec, "radius"), _number(spec, "length"), **common, **named)
    if shape == "polyhedron":
        return random_polyhedron(
            _integer(spec, "seed"),
            _integer(spec, "n_points", 12),
            _vector(spec, "scale", (0.03, 0.02, 0.02), allow_scalar=True),
            **common, **named,
        )
    if shape == "mesh":
        mesh_scale = _number(spec, "mesh_scale", 1.0)
        if mesh_scale <= 0:
            raise _field_error("mesh_scale", f"must be > 0, got {mesh_scale}")
        return load_mesh(
            _path(spec, "mesh_path", base_dir),
            mesh_scale,
            visual_path=_path(spec, "visual_mesh_path", base_dir, required=False),
            name=name, **common,
        )
    # ycb
    return load_ycb(_ycb_folder(_path(spec, "mesh_path", base_dir)), mass=mass_arg, pose=pose, name=name)


def _ycb_folder(p: Path) -> Path:
    """A relative YCB folder that does not exist where given is looked up among the objects the
    package ships (``data/ycb/`` of the source tree or of ``share/handgrasp_ros``)."""
    if p.is_absolute() or p.is_dir():
        return p
    from handgrasp_ros.resources import ycb_dir

    shipped = ycb_dir() / p
    return shipped if shipped.is_dir() else p


# ---------------------------------------------------------------------- CLI strings
def _str_float(key: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise _field_error(key, f"{text!r} is not a number") from None


def _str_int(key: str, text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise _field_error(key, f"{text!r} is not an integer") from None


def _str_vector(key: str, text: str) -> list[float] | float:
    items = [t for t in text.lower().split("x")]
    if len(items) == 1:
        return _str_float(key, items[0])
    return [_str_float(key, t) for t in items]


_STRING_FIELDS: dict[str, Callable[[str, str], Any]] = {
    "size": _str_vector,
    "radius": _str_float,
    "length": _str_float,
    "seed": _str_int,
    "n_points": _str_int,
    "scale": _str_vector,
    "mesh_path": lambda k, t: t,
    "mesh_scale": _str_float,
    "visual_mesh_path": lambda k, t: t,
    "mass": _str_float,
    "density": _str_float,
    "name": lambda k, t: t,
}


def parse_object_string(text: str, ycb_root: Path | str | None = None) -> dict[str, Any]:
    """A spec dict (for :func:`load_object`) from a CLI object string.

    Forms: ``<shape>:key=value,key=value`` with vectors written ``AxBxC``
    (``box:size=0.05x0.05x0.08``, ``cylinder:radius=0.035,length=0.1``,
    ``polyhedron:seed=7,n_points=20``, ``sphere:radius=0.03,mass=0.1``);
    ``ycb:<Folder>[,key=value...]`` (the folder is looked up under ``ycb_root`` when given);
    ``mesh:<path>[,mesh_scale=0.001]``; or a plain path to a .stl/.obj/.ply file. Pose keys are
    not accepted (pass position / orientation_rpy separately).
    """
    if not isinstance(text, str) or not text.strip():
        raise ObjectError("object string: empty (e.g. 'cylinder:radius=0.035,length=0.1')")
    text = text.strip()
    head, sep, rest = text.partition(":")
    shape = head.strip().lower()
    if not sep or shape not in SHAPES:
        looks_like_shape = sep and head.isidentifier() and Path(text).suffix.lower() not in MESH_SUFFIXES
        if looks_like_shape:
            raise ObjectError(f"object string {text!r}: unknown shape {head!r} (one of {', '.join(SHAPES)})")
        return {"shape": "mesh", "mesh_path": text}

    out: dict[str, Any] = {"shape": shape}
    tokens = [t.strip() for t in rest.split(",")] if rest.strip() else []
    for i, token in enumerate(tokens):
        if not token:
            continue
        key, eq, value = token.partition("=")
        key = key.strip()
        if not eq:
            if i == 0 and shape in ("mesh", "ycb"):
                out["mesh_path"] = token
                continue
            raise ObjectError(f"object string {text!r}: expected key=value, got {token!r}")
        if key in _POSE_KEYS:
            raise ObjectError(
                f"object string {text!r}: '{key}' is not part of an object string; pass the pose separately"
            )
        if key not in _STRING_FIELDS:
            raise ObjectError(
                f"object string {text!r}: unknown field {key!r} (known: {', '.join(_STRING_FIELDS)})"
            )
        out[key] = _STRING_FIELDS[key](key, value.strip())
    if shape == "ycb" and ycb_root is not None and "mesh_path" in out:
        out["mesh_path"] = str(Path(ycb_root) / out["mesh_path"])  # an absolute path stays as is
    return out
