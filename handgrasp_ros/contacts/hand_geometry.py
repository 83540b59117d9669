"""The hand's collision geometry: fcl and coal shapes per link, built from the URDF's one parse.

The URDF is read once, by :class:`~handgrasp_ros.hand.chain.HandTree` (joints, collision
elements as numbers); every link's collision elements become fcl shapes in the link frame (m):

* a ``<cylinder>`` whose two end caps are ``<sphere>`` elements of the same radius centred on
  the cylinder's axis ends (how :mod:`handgrasp_ros.hand.urdf` writes a finger link) becomes
  one ``fcl.Capsule`` along the cylinder's axis (its local z);
* any other cylinder or sphere becomes an ``fcl.Cylinder`` / ``fcl.Sphere``;
* a ``<box>`` becomes an ``fcl.Box``;
* a ``<mesh filename=... scale=...>`` becomes an ``fcl.BVHModel`` of the file (``file://``
  and plain paths; relative paths against ``base_dir``), scaled per axis.

Link poses follow from joint angles through the tree's general chain
(:meth:`HandGeometry.link_pose`, :meth:`~handgrasp_ros.hand.chain.HandTree.link_pose`), which
agrees with Pinocchio's; a pose is ``(p, q)``: position (m, palm frame) and unit quaternion
``(w, x, y, z)`` of palm <- link.

:func:`shape_normal` gives a link shape's outward surface normal at a contact (the contact normal
at an object's edges and vertices, see :meth:`~handgrasp_ros.contacts.contact_query.ContactScene.surface_contact`).

Primitive shapes (capsule, cylinder, sphere, box) also carry the same shape as a ``coal``
geometry (:attr:`LinkShape.coal_geometry`): :mod:`~handgrasp_ros.contacts.contact_query` uses
coal's exact GJK/EPA against convex object parts (see there why both libraries are used).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import coal
import fcl
import numpy as np

from handgrasp_ros.exceptions import UrdfError
from handgrasp_ros.hand.chain import CollisionElement, HandTree, JointInfo
from handgrasp_ros.spatial import Quat, Vec, pose_matrix, quat_rotate, quat_to_matrix

__all__ = ["HandGeometry", "JointInfo", "LinkShape", "shape_normal"]


# ------------------------------------------------------------------------ data
@dataclass(frozen=True)
class LinkShape:
    """One collision shape of a link.

    Attributes:
        link: URDF link name.
        kind: ``capsule``, ``cylinder``, ``sphere``, ``box`` or ``mesh``.
        geometry: the fcl geometry (in its own shape frame).
        p: shape frame origin in the link frame, m.
        q: shape frame orientation in the link frame, quaternion (w, x, y, z).
        reach: largest distance from the link frame origin to any point of the shape, m.
        radius: capsule / sphere / cylinder radius, m (0 for box and mesh).
        half_length: half of the capsule / cylinder axis length, m (0 otherwise).
        coal_geometry: the same shape as a coal geometry (capsule, cylinder, sphere, box;
            None for a mesh, which only has the fcl BVH).
    """

    link: str
    kind: str
    geometry: fcl.CollisionGeometry
    p: Vec
    q: Quat
    reach: float
    radius: float = 0.0
    half_length: float = 0.0
    coal_geometry: object = None


@dataclass
class HandGeometry:
    """Collision shapes per link, with the joint tree they hang on (one URDF parse).

    Attributes:
        tree: the parsed URDF (:class:`~handgrasp_ros.hand.chain.HandTree`).
        shapes: link name -> its collision shapes (links without any are absent).
    """

    tree: HandTree
    shapes: dict[str, list[LinkShape]]

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_urdf(cls, urdf: str, base_dir: Path | str | None = None) -> HandGeometry:
        """Parse a URDF text; mesh paths that are relative resolve against ``base_dir``."""
        return cls.from_tree(HandTree.from_urdf(urdf), base_dir)

    @classmethod
    def from_tree(cls, tree: HandTree, base_dir: Path | str | None = None) -> HandGeometry:
        """The shapes of an already parsed URDF; relative mesh paths against ``base_dir``."""
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        return cls(tree=tree, shapes={l: [_shape(e, base) for e in els] for l, els in tree.collisions.items()})

    @classmethod
    def from_kinematics(cls, kin) -> HandGeometry:
        """The geometry of the URDF a :class:`~handgrasp_ros.kinematics.HandKinematics` was built
        from (its parsed tree: no second parse)."""
        base = kin.config.source.parent if kin.config.source is not None else None
        return cls.from_tree(kin.tree, base)

    @property
    def root(self) -> str:
        """The root link (``palm``)."""
        return self.tree.root

    @property
    def joints(self) -> dict[str, JointInfo]:
        """Child link name -> the joint that moves it."""
        return self.tree.joints

    # ---------------------------------------------------------------- kinematics
    def chain(self, link: str) -> list[JointInfo]:
        """Joints from the root down to ``link`` (root first)."""
        return self.tree.chain(link)

    def link_pose(self, link: str, angles: Mapping[str, float]) -> tuple[Vec, Quat]:
        """Pose palm <- link: position (m) and quaternion, for joint angles by name (rad; absent = 0)."""
        return self.tree.link_pose(link, angles)

    def link_poses(self, angles: Mapping[str, float]) -> dict[str, np.ndarray]:
        """4x4 pose palm <- link of every link with collision shapes."""
        return {l: pose_matrix(*self.link_pose(l, angles)) for l in self.shapes}

    def reach(self, link: str) -> float:
        """Largest distance from the link origin to a point of its collision shapes, m."""
        return max((s.reach for s in self.shapes.get(link, [])), default=0.0)


# ------------------------------------------------------------------------ shapes
def _norm(v: Sequence[float]) -> float:
    return math.sqrt(sum(c * c for c in v))


def _mesh_path(filename: str, base: Path) -> Path:
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    elif filename.startswith("package://"):
        raise UrdfError(f"URDF mesh {filename!r}: package:// URIs are not resolved; use file:// or a path")
    p = Path(filename)
    return p if p.is_absolute() else base / p


def _bvh(vertices: np.ndarray, faces: np.ndarray) -> fcl.BVHModel:
    m = fcl.BVHModel()
    m.beginModel(len(vertices), len(faces))
    m.addSubModel(np.ascontiguousarray(vertices, dtype=float), np.ascontiguousarray(faces, dtype=np.int32))
    m.endModel()
    return m


def _shape(e: CollisionElement, base: Path) -> LinkShape:
    """The fcl (and coal) shape of one collision element."""
    link, p, q, r, h = e.link, e.p, e.q, e.radius, e.half_length
    if e.kind == "capsule":
        axis = quat_rotate(q, (0.0, 0.0, 1.0))
        reach = max(_norm([p[k] + sgn * h * axis[k] for k in range(3)]) for sgn in (-1.0, 1.0)) + r
        return LinkShape(link, "capsule", fcl.Capsule(r, 2.0 * h), p, q, reach, r, h, coal.Capsule(r, 2.0 * h))
    if e.kind == "cylinder":
        return LinkShape(link, "cylinder", fcl.Cylinder(r, 2.0 * h), p, q, _norm(p) + math.hypot(r, h), r, h,
                         coal.Cylinder(r, 2.0 * h))
    if e.kind == "sphere":
        return LinkShape(link, "sphere", fcl.Sphere(r), p, q, _norm(p) + r, r, coal_geometry=coal.Sphere(r))
    if e.kind == "box":
        sx, sy, sz = e.size
        return LinkShape(link, "box", fcl.Box(sx, sy, sz), p, q, _norm(p) + 0.5 * _norm((sx, sy, sz)),
                         coal_geometry=coal.Box(sx, sy, sz))
    import trimesh

    path = _mesh_path(e.filename, base)
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as err:  # noqa: BLE001 - trimesh raises many types
        raise UrdfError(f"URDF link {link!r}: cannot read mesh {path}: {err}") from None
    v = np.asarray(mesh.vertices, dtype=float) * np.asarray(e.scale)
    if len(mesh.faces) == 0:
        raise UrdfError(f"URDF link {link!r}: mesh {path} has no triangles")
    pts = np.array([quat_rotate(q, x) for x in v]) + np.asarray(p)
    reach = float(np.linalg.norm(pts, axis=1).max())
    return LinkShape(link, "mesh", _bvh(v, np.asarray(mesh.faces)), p, q, reach)


# ------------------------------------------------------------------------ contact normals
def shape_normal(shape: LinkShape, pose: tuple[Vec, Quat], point: Sequence[float], link_point=None,
                 sd: float = 0.0) -> np.ndarray | None:
    """The link shape's outward unit surface normal at its point nearest ``point`` (palm frame,
    m; the object's nearest point): the contact normal where the object offers none (an edge, a
    vertex), pointing from the link into the object. ``pose``: palm <- shape (p, q).

    * capsule (axis ``p +- h``, ``h = R(q) (0, 0, half_length)``): ``(x - a) / |x - a|``, ``a``
      the axis point nearest ``x = point``; a sphere likewise with ``a = p``. At a stop
      ``|x - a|`` is the radius (> 0) within the stopping window, so this is well defined where
      the direction between the two nearest points (~1e-5 m apart) is not;
    * box: from the nearest box point to ``x`` when ``x`` lies more than 1e-7 m outside, else the
      normal of the box face ``x`` lies on;
    * otherwise the direction from ``link_point`` to ``point`` when they are more than 1e-7 m
      apart (``sd``: their signed distance); None when there is nothing well defined."""
    (px, py, pz), q = pose
    x = np.asarray(point, dtype=float)
    c = np.array((px, py, pz))
    if shape.kind in ("capsule", "sphere"):
        u = x - c
        if shape.kind == "capsule" and shape.half_length > 0.0:
            h = np.array(quat_rotate(q, (0.0, 0.0, shape.half_length)))
            t = max(-1.0, min(1.0, float(u @ h) / float(h @ h)))
            u = u - t * h
        nu = float(np.linalg.norm(u))
        return u / nu if nu > 1e-3 * shape.radius else None
    if shape.kind == "box" and shape.coal_geometry is not None:
        R = quat_to_matrix(q)
        loc = R.T @ (x - c)
        half = np.asarray(shape.coal_geometry.halfSide, dtype=float)
        out = loc - np.clip(loc, -half, half)
        no = float(np.linalg.norm(out))
        if no > 1e-7:
            return R @ (out / no)
        i = int(np.argmax(np.abs(loc) - half))
        e = np.zeros(3)
        e[i] = 1.0 if loc[i] >= 0.0 else -1.0
        return R @ e
    if link_point is not None and sd > 1e-7:
        u = x - np.asarray(link_point, dtype=float)
        nu = float(np.linalg.norm(u))
        return u / nu if nu > 0.0 else None
    return None
