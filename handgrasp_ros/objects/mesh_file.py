"""Objects from mesh files (STL, OBJ, PLY) and from vertex/triangle arrays.

* Units: the file's coordinates are multiplied by ``scale`` (e.g. 0.001 for a millimetre STL)
  to give metres in the object frame (the file's own frame).
* An OBJ with several ``o`` blocks (a convex decomposition such as YCB's
  ``collision_vhacd.obj``) becomes several collision parts of ONE object, in file order
  (trimesh 5.2 keyword ``split_objects=True``; the singular ``split_object`` is silently
  ignored and only splits by material).
* Collision parts are re-indexed by position (duplicate vertices merged, so per-corner
  normals/UVs no longer split the surface) before the watertight test.
* A separate visual mesh (``visual_path``) is loaded as-is (``process=False``, materials kept)
  and only checked for finite vertices; its volume is never used.
* Mass: ``mass`` (kg) when given, else density x volume, allowed only when every collision
  part is watertight (see :class:`~handgrasp_ros.objects.body.GraspObject`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh

from handgrasp_ros.exceptions import ObjectError
from handgrasp_ros.objects.body import DEFAULT_DENSITY, GraspObject, check_positive

#: File suffixes understood (lower case).
MESH_SUFFIXES = (".stl", ".obj", ".ply")


def _check_file(path: Path | str) -> Path:
    p = Path(path)
    if not p.exists():
        raise ObjectError(f"mesh file {p}: does not exist")
    if not p.is_file():
        raise ObjectError(f"mesh file {p}: is not a file")
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise ObjectError(
            f"mesh file {p}: unsupported format {suffix or '(no suffix)'!r} (use .stl, .obj or .ply)"
        )
    if p.stat().st_size == 0:
        raise ObjectError(f"mesh file {p}: is empty (0 bytes)")
    return p


def _load_scene(p: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    """(vertices, faces) of every triangle mesh in the file, scene transforms applied."""
    try:
        scene = trimesh.load(
            str(p), file_type=p.suffix.lower()[1:], force="scene",
            split_objects=True, group_material=False, process=False,
        )
    except Exception as exc:  # trimesh raises many types on garbage input
        raise ObjectError(f"mesh file {p}: not a readable {p.suffix.lower()[1:].upper()} mesh ({exc})") from None
    nodes = list(scene.graph.nodes_geometry)
    if p.suffix.lower() == ".obj":
        nodes = _file_order(p, nodes, scene)
    out = []
    for node in nodes:
        transform, geom_name = scene.graph[node]
        geom = scene.geometry.get(geom_name)
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        v = np.asarray(geom.vertices, dtype=float)
        if not np.all(np.isfinite(v)):
            raise ObjectError(f"mesh file {p}: vertices contain NaN or inf")
        if not np.allclose(transform, np.eye(4)):
            v = trimesh.transform_points(v, transform)
        out.append((v, np.asarray(geom.faces, dtype=np.int64)))
    if not out:
        raise ObjectError(f"mesh file {p}: contains no triangles (empty or not a mesh file)")
    return out


def _file_order(p: Path, nodes: list, scene: trimesh.Scene) -> list:
    """Scene nodes sorted by where their ``o`` block appears in the OBJ (trimesh reverses it)."""
    try:
        names = [
            line[2:].strip()
            for line in p.read_text(errors="replace").splitlines()
            if line.startswith("o ")
        ]
    except OSError:
        return nodes
    rank = {name: i for i, name in reversed(list(enumerate(names)))}

    def key(item: tuple[int, object]) -> tuple[int, int]:
        i, node = item
        geom_name = scene.graph[node][1]
        return (rank.get(geom_name, len(names)), i)

    return [node for _, node in sorted(enumerate(nodes), key=key)]


def read_collision_parts(path: Path | str, scale: float = 1.0) -> list[trimesh.Trimesh]:
    """Collision parts of a mesh file, object frame, metres (file units x ``scale``).

    One part per ``o`` block of an OBJ; one part for an STL or PLY. Raises
    :class:`ObjectError` for a missing, empty, unreadable or non-finite file.
    """
    p = _check_file(path)
    s = check_positive(scale, f"mesh file {p}: scale")
    parts = []
    for v, f in _load_scene(p):
        parts.append(trimesh.Trimesh(vertices=v * s, faces=f, process=True))
    return parts


def read_visual_mesh(path: Path | str, scale: float = 1.0) -> trimesh.Trimesh:
    """A display mesh, object frame, metres: loaded as-is (``process=False``), all parts joined."""
    p = _check_file(path)
    s = check_positive(scale, f"visual mesh file {p}: scale")
    try:
        mesh = trimesh.load(str(p), file_type=p.suffix.lower()[1:], force="mesh", process=False)
    except Exception as exc:
        raise ObjectError(f"visual mesh file {p}: not a readable mesh ({exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ObjectError(f"visual mesh file {p}: contains no triangles")
    if not np.all(np.isfinite(mesh.vertices)):
        raise ObjectError(f"visual mesh file {p}: vertices contain NaN or inf")
    if s != 1.0:
        mesh.apply_scale(s)
    return mesh


def load_mesh(
    path: Path | str,
    scale: float = 1.0,
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
    visual_path: Path | str | None = None,
    visual_scale: float | None = None,
    pose: np.ndarray | None = None,
    name: str | None = None,
    kind: str = "mesh",
) -> GraspObject:
    """An object from a mesh file (STL/OBJ/PLY).

    ``scale``: file units to metres. ``visual_path``: optional display mesh in the same object
    frame, scaled by ``visual_scale`` (default ``scale``). ``mass`` kg (required when a part is
    not watertight), ``density`` kg/m^3, ``pose`` T_palm_object. ``name`` defaults to the stem.
    """
    p = Path(path)
    parts = read_collision_parts(p, scale)
    visual = None
    if visual_path is not None:
        visual = read_visual_mesh(visual_path, scale if visual_scale is None else visual_scale)
    return GraspObject.from_parts(
        name or p.stem, parts, mass=mass, density=density, visual=visual, pose=pose,
        kind=kind, source=f"mesh file {p}",
    )


def from_arrays(
    vertices: Sequence[Sequence[float]] | np.ndarray,
    triangles: Sequence[Sequence[int]] | np.ndarray,
    *,
    scale: float = 1.0,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
    pose: np.ndarray | None = None,
    name: str = "mesh",
) -> GraspObject:
    """An object from arrays received at run time (e.g. a shape_msgs/Mesh converted by a node).

    ``vertices``: (n, 3) object frame, metres after ``scale``. ``triangles``: (m, 3) vertex
    indices in [0, n). One collision part. Raises :class:`ObjectError` naming the array at fault.
    """
    try:
        v = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ObjectError(f"mesh {name!r}: vertices are not numeric") from None
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
        raise ObjectError(f"mesh {name!r}: vertices must have shape (n, 3) with n > 0, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ObjectError(f"mesh {name!r}: vertices contain NaN or inf")
    t_raw = np.asarray(triangles)
    if t_raw.ndim != 2 or t_raw.shape[1] != 3 or t_raw.shape[0] == 0:
        raise ObjectError(f"mesh {name!r}: triangles must have shape (m, 3) with m > 0, got {t_raw.shape}")
    if t_raw.dtype.kind not in "iu":
        if t_raw.dtype.kind != "f" or not np.all(np.isfinite(t_raw)) or np.any(t_raw != np.round(t_raw)):
            raise ObjectError(f"mesh {name!r}: triangles must hold integer vertex indices")
    t = t_raw.astype(np.int64)
    bad = (t < 0) | (t >= len(v))
    if np.any(bad):
        first = int(t[bad][0])
        raise ObjectError(
            f"mesh {name!r}: triangle index {first} out of range [0, {len(v) - 1}] "
            f"({int(bad.sum())} bad indices)"
        )
    s = check_positive(scale, f"mesh {name!r}: scale")
    part = trimesh.Trimesh(vertices=v * s, faces=t, process=True)
    return GraspObject.from_parts(
        name, [part], mass=mass, density=density, pose=pose, kind="mesh", source=f"mesh {name!r}"
    )
