"""The hand's collision geometry and its kinematic tree, read from the URDF.

Every link's ``<collision>`` elements become fcl shapes in the link frame (m):

* a ``<cylinder>`` whose two end caps are ``<sphere>`` elements of the same radius centred on
  the cylinder's axis ends (how :mod:`handgrasp_ros.hand.urdf` writes a finger link) becomes
  one ``fcl.Capsule`` along the cylinder's axis (its local z);
* any other cylinder or sphere becomes an ``fcl.Cylinder`` / ``fcl.Sphere``;
* a ``<box>`` becomes an ``fcl.Box``;
* a ``<mesh filename=... scale=...>`` becomes an ``fcl.BVHModel`` of the file (``file://``
  and plain paths; relative paths against ``base_dir``), scaled per axis.

The joints (origin, axis, type) are parsed too, so link poses follow from joint angles with a
small quaternion forward kinematics (:meth:`HandGeometry.link_poses`) that agrees with
Pinocchio's; a pose is ``(p, q)``: position (m, palm frame) and unit quaternion ``(w, x, y, z)``
of palm <- link.

:func:`shape_normal` gives a link shape's outward surface normal at a contact (the contact normal
at an object's edges and vertices, see :meth:`~handgrasp_ros.contacts.contact_query.ContactScene.surface_contact`).

Primitive shapes (capsule, cylinder, sphere, box) also carry the same shape as a ``coal``
geometry (:attr:`LinkShape.coal_geometry`): :mod:`~handgrasp_ros.contacts.contact_query` uses
coal's exact GJK/EPA against convex object parts (see there why both libraries are used).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import coal
import fcl
import numpy as np

from handgrasp_ros.exceptions import UrdfError
from handgrasp_ros.spatial import Quat, Vec, pose_matrix, quat_axis_angle, quat_from_rpy, quat_mul, quat_rotate, quat_to_matrix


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


@dataclass(frozen=True)
class JointInfo:
    """A URDF joint: parent/child links, origin in the parent frame, axis, type."""

    name: str
    parent: str
    child: str
    p: Vec
    q: Quat
    axis: Vec
    kind: str


@dataclass
class HandGeometry:
    """Collision shapes per link and the joint tree, from one URDF.

    Attributes:
        root: the root link (``palm``).
        shapes: link name -> its collision shapes (links without any are absent).
        joints: child link name -> the joint that moves it.
    """

    root: str
    shapes: dict[str, list[LinkShape]]
    joints: dict[str, JointInfo]
    _order: list[str] = field(default_factory=list, repr=False)

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_urdf(cls, urdf: str, base_dir: Path | str | None = None) -> HandGeometry:
        """Parse a URDF text; mesh paths that are relative resolve against ``base_dir``."""
        try:
            robot = ET.fromstring(urdf)
        except ET.ParseError as e:
            raise UrdfError(f"URDF is not valid XML: {e}") from None
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        shapes: dict[str, list[LinkShape]] = {}
        for link in robot.findall("link"):
            name = link.get("name", "")
            parsed = _link_shapes(name, link.findall("collision"), base)
            if parsed:
                shapes[name] = parsed
        joints: dict[str, JointInfo] = {}
        for j in robot.findall("joint"):
            origin = j.find("origin")
            xyz = _floats(origin.get("xyz", "0 0 0") if origin is not None else "0 0 0", 3)
            rpy = _floats(origin.get("rpy", "0 0 0") if origin is not None else "0 0 0", 3)
            ax_el = j.find("axis")
            axis = _floats(ax_el.get("xyz", "1 0 0") if ax_el is not None else "1 0 0", 3)
            n = math.sqrt(sum(a * a for a in axis)) or 1.0
            parent, child = j.find("parent"), j.find("child")
            if parent is None or child is None:
                raise UrdfError(f"URDF joint {j.get('name')!r} lacks a parent or child")
            joints[child.get("link", "")] = JointInfo(
                name=j.get("name", ""), parent=parent.get("link", ""), child=child.get("link", ""),
                p=tuple(xyz), q=quat_from_rpy(rpy), axis=tuple(a / n for a in axis),  # type: ignore[arg-type]
                kind=j.get("type", "fixed"),
            )
        children = set(joints)
        roots = [l.get("name", "") for l in robot.findall("link") if l.get("name") not in children]
        if len(roots) != 1:
            raise UrdfError(f"URDF must have exactly one root link, found {roots}")
        return cls(root=roots[0], shapes=shapes, joints=joints)

    @classmethod
    def from_kinematics(cls, kin) -> HandGeometry:
        """The geometry of the URDF a :class:`~handgrasp_ros.kinematics.HandKinematics` was built from."""
        base = kin.config.source.parent if kin.config.source is not None else None
        return cls.from_urdf(kin.urdf, base)

    # ---------------------------------------------------------------- kinematics
    def chain(self, link: str) -> list[JointInfo]:
        """Joints from the root down to ``link`` (root first)."""
        out = []
        while link in self.joints:
            j = self.joints[link]
            out.append(j)
            link = j.parent
        return out[::-1]

    def link_pose(self, link: str, angles: Mapping[str, float]) -> tuple[Vec, Quat]:
        """Pose palm <- link: position (m) and quaternion, for joint angles by name (rad; absent = 0)."""
        p: Vec = (0.0, 0.0, 0.0)
        q: Quat = (1.0, 0.0, 0.0, 0.0)
        for j in self.chain(link):
            o = quat_rotate(q, j.p)
            p = (p[0] + o[0], p[1] + o[1], p[2] + o[2])
            q = quat_mul(q, j.q)
            if j.kind in ("revolute", "continuous"):
                q = quat_mul(q, quat_axis_angle(j.axis, angles.get(j.name, 0.0)))
            elif j.kind == "prismatic":
                d = quat_rotate(q, j.axis)
                a = angles.get(j.name, 0.0)
                p = (p[0] + a * d[0], p[1] + a * d[1], p[2] + a * d[2])
        return p, q

    def link_poses(self, angles: Mapping[str, float]) -> dict[str, np.ndarray]:
        """4x4 pose palm <- link of every link with collision shapes."""
        return {l: pose_matrix(*self.link_pose(l, angles)) for l in self.shapes}

    def reach(self, link: str) -> float:
        """Largest distance from the link origin to a point of its collision shapes, m."""
        return max((s.reach for s in self.shapes.get(link, [])), default=0.0)


# ------------------------------------------------------------------------ parsing
def _floats(text: str, n: int) -> list[float]:
    try:
        vals = [float(t) for t in text.split()]
    except ValueError:
        raise UrdfError(f"URDF: {text!r} is not {n} numbers") from None
    if len(vals) != n:
        raise UrdfError(f"URDF: {text!r} is not {n} numbers")
    return vals


def _origin(el: ET.Element) -> tuple[Vec, Quat]:
    o = el.find("origin")
    xyz = _floats(o.get("xyz", "0 0 0"), 3) if o is not None else [0.0, 0.0, 0.0]
    rpy = _floats(o.get("rpy", "0 0 0"), 3) if o is not None else [0.0, 0.0, 0.0]
    return tuple(xyz), quat_from_rpy(rpy)  # type: ignore[return-value]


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


def _link_shapes(link: str, collisions: list[ET.Element], base: Path) -> list[LinkShape]:
    raw = []  # (kind, attrs, p, q)
    for c in collisions:
        g = c.find("geometry")
        if g is None or len(g) == 0:
            continue
        el = g[0]
        p, q = _origin(c)
        raw.append((el.tag, el.attrib, p, q))
    out: list[LinkShape] = []
    used = set()
    # Merge a cylinder with the two spheres capping its ends into one capsule.
    for i, (kind, attrs, p, q) in enumerate(raw):
        if kind != "cylinder":
            continue
        r, length = float(attrs["radius"]), float(attrs["length"])
        axis = quat_rotate(q, (0.0, 0.0, 1.0))
        ends = [tuple(p[k] + s * 0.5 * length * axis[k] for k in range(3)) for s in (-1.0, 1.0)]
        caps = []
        for end in ends:
            for k, (kind2, attrs2, p2, _q2) in enumerate(raw):
                if kind2 == "sphere" and k not in used and k not in caps and abs(float(attrs2["radius"]) - r) < 1e-12 \
                        and _norm([p2[m] - end[m] for m in range(3)]) < 1e-9:
                    caps.append(k)
                    break
        reach = max(_norm(e) for e in ends) + r
        if len(caps) == 2:
            used.update([i, *caps])
            out.append(LinkShape(link, "capsule", fcl.Capsule(r, length), p, q, reach, r, 0.5 * length,
                                 coal.Capsule(r, length)))
    for i, (kind, attrs, p, q) in enumerate(raw):
        if i in used:
            continue
        if kind == "cylinder":
            r, length = float(attrs["radius"]), float(attrs["length"])
            reach = _norm(p) + math.hypot(r, 0.5 * length)
            out.append(LinkShape(link, "cylinder", fcl.Cylinder(r, length), p, q, reach, r, 0.5 * length,
                                 coal.Cylinder(r, length)))
        elif kind == "sphere":
            r = float(attrs["radius"])
            out.append(LinkShape(link, "sphere", fcl.Sphere(r), p, q, _norm(p) + r, r, coal_geometry=coal.Sphere(r)))
        elif kind == "box":
            sx, sy, sz = _floats(attrs["size"], 3)
            out.append(LinkShape(link, "box", fcl.Box(sx, sy, sz), p, q, _norm(p) + 0.5 * _norm((sx, sy, sz)),
                                 coal_geometry=coal.Box(sx, sy, sz)))
        elif kind == "mesh":
            import trimesh

            path = _mesh_path(attrs["filename"], base)
            scale = _floats(attrs.get("scale", "1 1 1"), 3)
            try:
                mesh = trimesh.load(str(path), force="mesh")
            except Exception as e:  # noqa: BLE001 - trimesh raises many types
                raise UrdfError(f"URDF link {link!r}: cannot read mesh {path}: {e}") from None
            v = np.asarray(mesh.vertices, dtype=float) * np.asarray(scale)
            if len(mesh.faces) == 0:
                raise UrdfError(f"URDF link {link!r}: mesh {path} has no triangles")
            pts = np.array([quat_rotate(q, x) for x in v]) + np.asarray(p)
            reach = float(np.linalg.norm(pts, axis=1).max())
            out.append(LinkShape(link, "mesh", _bvh(v, np.asarray(mesh.faces)), p, q, reach))
        else:
            raise UrdfError(f"URDF link {link!r}: unsupported collision geometry <{kind}>")
    return out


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
