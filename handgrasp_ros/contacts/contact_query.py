"""Contacts between the hand and an object at one configuration, with coal and python-fcl.

:class:`ContactScene` caches the collision objects of the hand links (from the URDF, see
:mod:`~handgrasp_ros.contacts.hand_geometry`) and of every collision part of one
:class:`~handgrasp_ros.objects.GraspObject`; a query only moves the link objects.

Why two collision libraries:

* **analytic object parts** (one sphere, capsule or cylinder, :func:`analytic_shape`) are coal's
  ``Sphere`` / ``Capsule`` / ``Cylinder``, queried as the solids themselves;
* **convex object parts** (convex polyhedra, boxes, the parts of a convex decomposition)
  are ``coal.Convex`` hulls, queried against the primitive link shapes with coal's GJK/EPA
  (``coal.ComputeDistance``): exact (it agrees with an independent separating-axis /
  point-triangle reference to ~1e-16 m on thousands of random capsule poses, penetrating ones
  included: a signed distance), and ~2-5 us per call. python-fcl 0.7's ``fcl.Convex`` distance is
  unsafe (it reported 7.9e-5 m for an overlapping capsule), and its BVH distance is slower
  (~20-30 us) and over-estimates separated capsule distances by up to ~2e-5 m (relative ~1e-3),
  and measures only to the surface (a capsule wholly inside a BVH reads positive);
* **non-convex object parts** are coal ``BVHModelOBBRSS`` meshes (:func:`coal_bvh`: exact
  against coal's GJK where the part is convex, ~35 us on 1,000 faces, vs python-fcl's ~150 us
  and its over-estimates), and for conservative advancement their convex hull too: the hull's
  distance is a lower bound of the part's, so far from the part only the hull is queried
  (``hull_above`` of :meth:`ContactScene.link_distance_witness`);
* **everything else** (mesh links; every part with ``use_coal=False``) stays a python-fcl
  ``BVHModel``, queried with python-fcl as before.

coal's ``ComputeDistance`` keeps raw pointers to its two geometries: the scene holds a
reference to every geometry for as long as the functor lives (a dropped temporary crashes).

Per (link, part) pair within ``margin`` of touching, :meth:`ContactScene.contacts` gives one
:class:`~handgrasp_ros.contacts.contact.Contact` in the palm frame:

* coal pairs: coal's signed distance and its witness point on the part (exact, also when
  penetrating: the depth is the exact penetration depth);
* fcl pairs, separated or touching (fcl distance >= 0): the nearest point on the object and
  the distance; python-fcl 0.7 returns the nearest points of some pairs (capsule/mesh,
  mesh/convex) in swapped order and a sphere's in its local frame, so the object point is
  taken as the candidate lying on the object's surface (checked against the part's triangles);
* fcl pairs, penetrating: fcl collide; the deepest contact's position projected onto the
  object surface, and its penetration depth (fcl's per-triangle estimate for a BVH: an
  upper-bound-like figure, not the exact depth; first contacts are found touching, with depth 0).

Spheres, capsules and cylinders (:func:`analytic_shape`) are queried as the solids themselves:
coal's ``Sphere`` / ``Capsule`` / ``Cylinder`` (and closed forms in the compiled search), their
surface point, feature and normal from :func:`primitive_surface`; their tessellation is kept
for display and for ``use_coal=False``. A box stays its 12-triangle mesh, which is exact.

At an edge or a vertex the inward normal is the link's surface normal at the contact
(:func:`~handgrasp_ros.contacts.hand_geometry.shape_normal`), the direction between the two
nearest points. The face, the feature (face/edge/vertex) and the face normal come from the
part's triangles at that point (:func:`~handgrasp_ros.contacts.surface.nearest_surface_point`, through its
plane-pruned plain-float form :func:`~handgrasp_ros.contacts.surface.nearest_surface_point_planes`
on the part's precomputed :class:`~handgrasp_ros.contacts.surface.MeshPlanes`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import coal
import fcl
import numpy as np
import trimesh

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.contacts.hand_geometry import HandGeometry, LinkShape, shape_normal
from handgrasp_ros.contacts.surface import ON_SURFACE_TOL, MeshPlanes, mesh_planes, nearest_surface_point_planes, triangle_bounds
from handgrasp_ros.hand.config import FINGER_NAMES
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.spatial import Quat, Vec, quat_from_matrix, quat_mul, quat_rotate, quat_to_matrix

#: Contacts are reported for link/part pairs closer than this, m.
DEFAULT_MARGIN = 1e-4


@dataclass
class _Part:
    """One collision part as placed (palm frame). Its triangles, face normals, triangle bounds
    and :class:`MeshPlanes` are derived from the object-frame mesh on first use, once per pose:
    an analytic part never needs them (its surface is closed form), a convex one only where a
    link touches it; rebuilding them for every pose was most of a primitive's plan."""

    index: int
    fcl_object: fcl.CollisionObject
    convex: bool
    centre: np.ndarray  # bounding sphere centre, palm frame, m
    radius: float  # bounding sphere radius, m
    mesh: trimesh.Trimesh  # object frame
    rotation: np.ndarray  # (3, 3) palm <- object
    vertices: np.ndarray  # (V, 3) palm frame
    coal_geometry: object = None  # coal.ConvexBase of a convex part (object frame), else None
    coal_tf: object = None  # coal.Transform3s palm <- object
    cx: float = 0.0  # centre as floats (hot loops)
    cy: float = 0.0
    cz: float = 0.0
    prim: tuple | None = None  # an analytic solid (kind, centre (3,), unit axis (3,), radius, half length), palm frame

    @cached_property
    def triangles(self) -> np.ndarray:
        """(F, 3, 3), palm frame, m."""
        return self.vertices[np.asarray(self.mesh.faces)]

    @cached_property
    def normals(self) -> np.ndarray:
        """(F, 3) outward unit face normals, palm frame."""
        return np.asarray(self.mesh.face_normals) @ self.rotation.T

    @cached_property
    def bounds(self) -> tuple:
        """Per triangle bounding spheres (:func:`surface.triangle_bounds`)."""
        return triangle_bounds(self.triangles)

    @cached_property
    def planes(self) -> MeshPlanes:
        """The triangles prepared for :func:`nearest_surface_point_planes`."""
        return mesh_planes(self.triangles, self.normals, self.bounds)


@dataclass
class _LinkObjects:
    link: str
    shapes: list[LinkShape]
    objects: list[fcl.CollisionObject]
    centre: Vec  # bounding sphere centre, link frame, m
    radius: float  # bounding sphere radius, m
    world_centre: Vec = (0.0, 0.0, 0.0)  # bounding sphere centre, palm frame, m (as placed)
    poses: list = field(default_factory=list)  # per shape (p, q) palm <- shape, as placed
    fcl_synced: bool = True  # the fcl objects are at ``poses``
    coal_tfs: list = field(default_factory=list)  # per shape coal.Transform3s (None: no coal shape)
    rot: list = field(default_factory=list)  # per shape (3, 3) rotation buffer
    pos: list = field(default_factory=list)  # per shape (3,) translation buffer
    coal_queries: list = field(default_factory=list)  # per shape: per part coal.ComputeDistance or None
    hull_queries: list = field(default_factory=list)  # per shape: per non-convex part, to its convex hull, or None


def part_geometry(mesh: trimesh.Trimesh, use_convex: bool = False) -> tuple[fcl.CollisionGeometry, bool]:
    """The python-fcl geometry of one object part (object frame) and whether it is convex.

    Always a BVH (python-fcl's ``fcl.Convex`` distance is unsafe, see the module docstring);
    ``use_convex=True`` gives an ``fcl.Convex``. Convex parts are queried with coal
    (:func:`coal_convex`); the BVH serves the fcl-only queries (mesh links).
    """
    v = np.ascontiguousarray(mesh.vertices, dtype=float)
    f = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    convex = bool(mesh.is_convex)
    if use_convex and convex:
        faces = np.hstack([np.full((len(f), 1), 3, dtype=np.int64), f]).ravel()
        return fcl.Convex(v, len(f), faces), True
    m = fcl.BVHModel()
    m.beginModel(len(v), len(f))
    m.addSubModel(v, f.astype(np.int32))
    m.endModel()
    return m, convex


def coal_convex(mesh: trimesh.Trimesh):
    """The coal convex hull (with vertex adjacency, for hill-climbing support) of a convex
    part's vertices, object frame; None when qhull cannot build it (a flat part)."""
    pts = coal.StdVec_Vec3s()
    for x in np.asarray(mesh.vertices, dtype=float):
        pts.append(np.array(x))
    try:
        return coal.Convex.convexHull(pts, True, None)
    except Exception:  # noqa: BLE001 - qhull errors on degenerate input
        return None


def coal_bvh(mesh: trimesh.Trimesh):
    """A coal ``BVHModelOBBRSS`` of a (non-convex) part's triangles, object frame.

    Its capsule distance agrees with coal's GJK on the part's convex hull to ~5e-17 m where
    the part is convex (3,000 random separated poses) and costs ~35 us on a 1,000-face mesh;
    python-fcl's BVH costs ~150 us there and over-estimates separations by up to ~2e-5 m.
    """
    m = coal.BVHModelOBBRSS()
    v = np.ascontiguousarray(mesh.vertices, dtype=float)
    f = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    m.beginModel(len(f), len(v))
    m.addVertices(v)
    m.addTriangles(f)
    m.endModel()
    return m


#: A contact overlapping deeper than this (m) keeps the object's normal at edges and vertices
#: (see :meth:`ContactScene.surface_contact`).
LINK_NORMAL_DEPTH = 1e-6

#: object kinds kept analytic in the contact queries, with the compiled kernel's codes; a box
#: stays its 12-triangle mesh: a convex polyhedron, so GJK on its 8 vertices and the face
#: planes are already its exact geometry
ANALYTIC_KINDS = {"sphere": 1, "capsule": 2, "cylinder": 3}


def analytic_shape(obj: GraspObject) -> tuple[str, float, float] | None:
    """``(kind, radius, half_length)`` (m, object frame: centred on the origin, axis z) when
    ``obj`` is one sphere, capsule or cylinder with its dimensions in ``params``, else None.
    A capsule's half length is half its cylindrical part, a cylinder's half its length."""
    if obj.kind not in ANALYTIC_KINDS or len(obj.collision_parts) != 1:
        return None
    try:
        r = float(obj.params["radius"])
        h = 0.0 if obj.kind == "sphere" else 0.5 * float(obj.params["length"])
    except (KeyError, TypeError, ValueError):
        return None
    if not (math.isfinite(r) and r > 0.0 and math.isfinite(h) and h >= 0.0):
        return None
    return obj.kind, r, h


def coal_primitive(kind: str, radius: float, half_length: float):
    """The coal shape of an analytic part (object frame, axis z, full length 2 half_length)."""
    if kind == "sphere":
        return coal.Sphere(radius)
    if kind == "capsule":
        return coal.Capsule(radius, 2.0 * half_length)
    return coal.Cylinder(radius, 2.0 * half_length)


def primitive_surface(prim: tuple, x: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, str]:
    """The nearest point of an analytic solid's surface to ``x`` (palm frame, m), its inward unit
    normal and feature: a sphere's or capsule's surface is smooth (``face``); a cylinder has its
    side and caps (``face``) and their rims (``edge``, within ``tol`` of both; the normal there
    is the mean of the two, which :meth:`ContactScene.surface_contact` replaces by the link's)."""
    kind, c, a, r, h = prim
    d = x - c
    z = float(d @ a)
    if kind != "cylinder":  # sphere (h = 0) or capsule: the axis segment grown by r
        q = c + max(-h, min(h, z)) * a
        u = x - q
        nu = float(np.linalg.norm(u))
        u = u / nu if nu > 0.0 else _any_perpendicular(a)
        return q + r * u, -u, "face"
    rho_v = d - z * a
    rho = float(np.linalg.norm(rho_v))
    u = rho_v / rho if rho > 0.0 else _any_perpendicular(a)
    sz = 1.0 if z >= 0.0 else -1.0
    inside = abs(z) <= h and rho <= r
    if inside:  # nearest of the side and the nearer cap
        if r - rho <= h - abs(z):
            y = c + z * a + r * u
        else:
            y = c + sz * h * a + rho_v
    else:
        y = c + max(-h, min(h, z)) * a + min(rho, r) * u
    zy = float((y - c) @ a)
    ry = float(np.linalg.norm(y - c - zy * a))
    on_side = abs(ry - r) <= tol
    on_cap = abs(abs(zy) - h) <= tol
    if on_side and on_cap:
        n = u + sz * a
        return y, -n / np.linalg.norm(n), "edge"
    if on_cap:
        return y, -sz * a, "face"
    return y, -u, "face"


def rim_nearest(prim: tuple, x: np.ndarray, e0, e1) -> tuple[np.ndarray, np.ndarray]:
    """A cylinder's rim point nearest the segment ``e0 e1`` (palm frame, m), starting from its
    rim point ``x``, and the unit direction from the segment's nearest point to it (the
    capsule's normal there): the squared distance from the rim point at angle ``phi`` to the
    segment, minimised over ``phi`` within 0.05 rad of ``x`` (a GJK witness is far closer)."""
    from scipy.optimize import minimize_scalar

    _kind, c, a, r, h = prim
    e0, e1 = np.asarray(e0, dtype=float), np.asarray(e1, dtype=float)
    cc = c + (h if float((x - c) @ a) >= 0.0 else -h) * a
    u = x - cc - float((x - cc) @ a) * a
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    d = e1 - e0
    dd = float(d @ d)

    def pair(phi: float) -> tuple[np.ndarray, np.ndarray]:
        q = cc + r * (math.cos(phi) * u + math.sin(phi) * v)
        t = 0.0 if dd <= 0.0 else min(1.0, max(0.0, float((q - e0) @ d) / dd))
        return q, e0 + t * d

    def f(phi: float) -> float:
        q, s = pair(phi)
        return float((q - s) @ (q - s))

    res = minimize_scalar(f, bounds=(-0.05, 0.05), method="bounded", options={"xatol": 1e-13})
    phi = float(res.x) if res.fun <= f(0.0) else 0.0
    q, s = pair(phi)
    n = q - s
    return q, n / np.linalg.norm(n)


def _any_perpendicular(a: np.ndarray) -> np.ndarray:
    t = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    v = t - (t @ a) * a
    return v / np.linalg.norm(v)


def _bounding_sphere(shapes: Sequence[LinkShape]) -> tuple[Vec, float]:
    if len(shapes) == 1 and shapes[0].kind in ("capsule", "sphere", "cylinder"):
        s = shapes[0]
        r = s.half_length + s.radius if s.kind == "capsule" else math.hypot(s.half_length, s.radius)
        return s.p, r
    return (0.0, 0.0, 0.0), max(s.reach for s in shapes)


#: most triangles per leaf of :func:`kernel_object`
LEAF_SIZE = 16


def _leaves(centres: np.ndarray, index: np.ndarray, out: list) -> None:
    """Split triangles (their centres) at the median of the widest axis, down to LEAF_SIZE."""
    if len(index) <= LEAF_SIZE:
        out.append(index)
        return
    c = centres[index]
    axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
    order = index[np.argsort(c[:, axis], kind="stable")]
    half = len(order) // 2
    _leaves(centres, order[:half], out)
    _leaves(centres, order[half:], out)


def leaf_order(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """A non-convex part's triangles in leaves of at most LEAF_SIZE nearby ones (a median split
    of their centres): ``(order, starts)``, leaf l being ``order[starts[l]:starts[l + 1]]``. Any
    rigid pose keeps the leaves compact, so this is computed once per part, in its own frame."""
    groups: list = []
    c = np.asarray(mesh.triangles_center, dtype=float)
    _leaves(c, np.arange(len(c)), groups)
    return np.concatenate(groups), np.cumsum([0] + [len(g) for g in groups])


def kernel_object(parts: Sequence[_Part], leaves: Sequence[tuple | None]) -> tuple:
    """The object for the compiled first-contact search (``contacts._geometry``), palm
    frame, as 8 arrays: every part's vertices (N, 3) and their offsets per part (int32, P + 1),
    part bounding spheres (P, 4); then the triangles of the non-convex parts (M, 9), leaf by
    leaf (``leaves``: :func:`leaf_order` per part, None for a convex one), their bounding
    spheres (M, 4), the leaves' bounding spheres (L, 4), each leaf's first triangle (int32,
    L + 1) and each part's first leaf (int32, P + 1; a convex part has none); last, per part a
    primitive row (P, 9): kind (0: vertices or triangles, else :data:`ANALYTIC_KINDS`), centre,
    unit axis, radius, half length."""
    tris, tri_s, leaf_s, leaf_start, part_leaves = [], [], [], [np.zeros(1, dtype=np.int64)], [0]
    m = 0  # triangles so far
    for p, lv in zip(parts, leaves):
        if lv is not None:
            order, starts = lv
            c, r = p.bounds
            T = p.triangles[order]
            tris.append(T.reshape(-1, 9))
            tri_s.append(np.hstack([c[order], r[order][:, None]]))
            # per leaf: the centre of its vertices' box, and their farthest distance from it
            pts = T.reshape(-1, 3)
            first = 3 * starts[:-1]
            lc = 0.5 * (np.minimum.reduceat(pts, first, axis=0) + np.maximum.reduceat(pts, first, axis=0))
            d = np.linalg.norm(pts - np.repeat(lc, 3 * np.diff(starts), axis=0), axis=1)
            leaf_s.append(np.hstack([lc, np.maximum.reduceat(d, first)[:, None]]))
            leaf_start.append(m + starts[1:])
            m += len(order)
        part_leaves.append(part_leaves[-1] + (0 if lv is None else len(lv[1]) - 1))
    return (
        np.ascontiguousarray(np.vstack([p.vertices for p in parts]), dtype=float),
        np.cumsum([0] + [len(p.vertices) for p in parts]).astype(np.int32),
        np.array([[*p.centre, p.radius] for p in parts], dtype=float),
        np.ascontiguousarray(np.vstack(tris) if tris else np.zeros((0, 9)), dtype=float),
        np.ascontiguousarray(np.vstack(tri_s) if tri_s else np.zeros((0, 4)), dtype=float),
        np.ascontiguousarray(np.vstack(leaf_s) if leaf_s else np.zeros((0, 4)), dtype=float),
        np.concatenate(leaf_start).astype(np.int32),
        np.array(part_leaves, dtype=np.int32),
        np.array([[0.0] * 9 if p.prim is None else
                   [float(ANALYTIC_KINDS[p.prim[0]]), *p.prim[1], *p.prim[2], p.prim[3], p.prim[4]] for p in parts],
                 dtype=float),
    )


class ContactScene:
    """The hand's links and one object as collision objects, for distance and contact queries.

    Args:
        hand: the hand's collision geometry.
        obj: the object (its pose is read now; call :meth:`set_object_pose` when it moves).
        finger_of_link: link name -> finger name (``palm`` for the palm); by default the part
            of the link name before the first ``_`` when that is a finger name.
        use_coal: query convex parts with coal (default); False: python-fcl BVH for every part.
    """

    def __init__(self, hand: HandGeometry, obj: GraspObject, finger_of_link: Mapping[str, str] | None = None,
                 use_coal: bool = True) -> None:
        self.hand = hand
        self.obj = obj
        self.use_coal = bool(use_coal)
        #: a sphere, capsule or cylinder queried as the solid itself (:func:`analytic_shape`; with
        #: coal only: use_coal=False measures the tessellation with python-fcl)
        self.analytic = analytic_shape(obj) if self.use_coal else None
        self._geoms = [part_geometry(p) for p in obj.collision_parts]
        if self.analytic is not None:
            self._geoms = [(g, True) for g, _c in self._geoms]
        self._coal_geoms = [(coal_convex(p) if convex else coal_bvh(p)) if self.use_coal else None
                            for p, (_g, convex) in zip(obj.collision_parts, self._geoms)]
        if self.analytic is not None:
            self._coal_geoms = [coal_primitive(*self.analytic)]
        # a non-convex part's convex hull: its distance is a cheap lower bound of the part's
        self._hull_geoms = [coal_convex(p) if (self.use_coal and not convex) else None
                            for p, (_g, convex) in zip(obj.collision_parts, self._geoms)]
        self._leaves = [None if convex else leaf_order(p) for p, (_g, convex) in zip(obj.collision_parts, self._geoms)]
        self.links: dict[str, _LinkObjects] = {}
        for link, shapes in hand.shapes.items():
            objs = [fcl.CollisionObject(s.geometry, fcl.Transform()) for s in shapes]
            c, r = _bounding_sphere(shapes)
            lo = _LinkObjects(link, shapes, objs, c, r)
            for s in shapes:
                lo.poses.append(((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)))
                lo.rot.append(np.eye(3))
                lo.pos.append(np.zeros(3))
                has = s.coal_geometry is not None
                lo.coal_tfs.append(coal.Transform3s() if has else None)
                # the functor holds raw pointers: s.coal_geometry and self._coal_geoms stay referenced
                lo.coal_queries.append([coal.ComputeDistance(s.coal_geometry, g) if (has and g is not None) else None
                                        for g in self._coal_geoms])
                lo.hull_queries.append([coal.ComputeDistance(s.coal_geometry, g) if (has and g is not None) else None
                                        for g in self._hull_geoms])
            self.links[link] = lo
        self.finger_of_link = dict(finger_of_link) if finger_of_link is not None else {
            l: (l.split("_")[0] if l.split("_")[0] in FINGER_NAMES else "palm") for l in hand.shapes
        }
        self._dreq = coal.DistanceRequest()
        if self.analytic is not None:  # a curved solid: GJK converges only asymptotically, so
            self._dreq.gjk_tolerance = 1e-10  # tighten its stop (1e-6 by default) for exact witnesses
        self._dres = coal.DistanceResult()
        self._fcl_req = fcl.DistanceRequest()
        self.parts: list[_Part] = []
        self.set_object_pose(obj.pose)
        self.place_link(hand.root, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))

    # ---------------------------------------------------------------- object
    def set_object_pose(self, pose: np.ndarray) -> None:
        """Move the object to ``pose`` (T_palm_object, 4x4); the geometry is reused."""
        self.pose = np.array(pose, dtype=float)  # a copy: the parts derive their triangles from it later
        R, t = self.pose[:3, :3], self.pose[:3, 3]
        tf = fcl.Transform(R, t)
        parts = []
        for i, (mesh, (geom, convex), cg) in enumerate(zip(self.obj.collision_parts, self._geoms, self._coal_geoms)):
            v = np.asarray(mesh.vertices) @ R.T + t
            ctf = coal.Transform3s(np.ascontiguousarray(R), np.ascontiguousarray(t)) if cg is not None else None
            prim = None
            if self.analytic is not None:  # the solid's own centre, axis and bounding sphere
                kind, r, h = self.analytic
                centre = t.copy()
                radius = r + h if kind != "cylinder" else math.hypot(r, h)
                prim = (kind, centre, np.ascontiguousarray(R[:, 2]), r, h)
            else:
                lo, hi = v.min(axis=0), v.max(axis=0)
                centre = 0.5 * (lo + hi)
                radius = float(np.linalg.norm(v - centre, axis=1).max())
            parts.append(_Part(i, fcl.CollisionObject(geom, tf), convex, centre, radius, mesh, R, v, cg, ctf,
                               float(centre[0]), float(centre[1]), float(centre[2]), prim))
        self.parts = parts
        #: the object for the compiled first-contact search (see :func:`kernel_object`); None
        #: when a part is not queried with coal
        self.kernel_object = kernel_object(parts, self._leaves) if parts and all(p.coal_geometry is not None for p in parts) \
            else None
        #: exactly one convex part, queried with coal: link_distance_witness's object point is
        #: exact and the part's support plane passes through it
        self.single_convex = len(parts) == 1 and parts[0].convex and parts[0].coal_geometry is not None \
            and parts[0].prim is None

    @property
    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """A sphere (centre, radius; palm frame, m) holding every object part."""
        c = np.mean([p.centre for p in self.parts], axis=0)
        return c, max(float(np.linalg.norm(p.centre - c)) + p.radius for p in self.parts)

    def support_min(self, n: Sequence[float]) -> float:
        """``min n . x`` over the object (unit ``n``; its vertices, or an analytic part's closed
        form ``c . n - h |a . n| - r`` (sphere, capsule), ``c . n - h |a . n| - r sqrt(1 - (a . n)^2)``
        (cylinder)): the object lies in ``n . x >= it``."""
        nn = np.asarray(n, dtype=float)
        out = math.inf
        for p in self.parts:
            if p.prim is None:
                out = min(out, float((p.vertices @ nn).min()))
                continue
            kind, c, a, r, h = p.prim
            an = float(a @ nn)
            lat = r * math.sqrt(max(0.0, 1.0 - an * an)) if kind == "cylinder" else r
            out = min(out, float(c @ nn) - h * abs(an) - lat)
        return out

    # ---------------------------------------------------------------- links
    def place_link(self, link: str, p: Vec, q: Quat) -> None:
        """Put a link's collision objects at the link pose palm <- link (p in m, quaternion q)."""
        lo = self.links.get(link)
        if lo is None:
            return
        for k, s in enumerate(lo.shapes):
            d = quat_rotate(q, s.p)
            ps = (p[0] + d[0], p[1] + d[1], p[2] + d[2])
            qs = quat_mul(q, s.q)
            lo.poses[k] = (ps, qs)
            T = lo.coal_tfs[k]
            if T is not None:
                R, t = lo.rot[k], lo.pos[k]
                quat_to_matrix(qs, R)
                t[0], t[1], t[2] = ps
                T.setRotation(R)
                T.setTranslation(t)
        lo.fcl_synced = False
        c = quat_rotate(q, lo.centre)
        lo.world_centre = (p[0] + c[0], p[1] + c[1], p[2] + c[2])

    @staticmethod
    def set_shape_pose(lo: _LinkObjects, k: int, ps: Vec, qs: Quat) -> None:
        """Put shape ``k`` of a link at palm <- shape ``(ps, qs)`` (unit quaternion); the caller
        updates ``lo.world_centre``. (:meth:`place_link` for callers that have the shape poses.)"""
        lo.poses[k] = (ps, qs)
        lo.fcl_synced = False
        T = lo.coal_tfs[k]
        if T is not None:
            t = lo.pos[k]
            t[0], t[1], t[2] = ps
            T.setQuatRotation(coal.Quaternion(*qs))
            T.setTranslation(t)

    def _sync_fcl(self, lo: _LinkObjects) -> None:
        if lo.fcl_synced:
            return
        for (ps, qs), o in zip(lo.poses, lo.objects):
            o.setTranslation(np.array(ps))
            o.setQuatRotation(np.array(qs))
        lo.fcl_synced = True

    def place(self, link_poses: Mapping[str, np.ndarray]) -> None:
        """Place links from 4x4 poses palm <- link (e.g. ``HandKinematics.link_poses``)."""
        for link, T in link_poses.items():
            if link in self.links:
                self.place_link(link, tuple(T[:3, 3]), quat_from_matrix(T[:3, :3]))  # type: ignore[arg-type]

    def place_angles(self, angles: Mapping[str, float]) -> None:
        """Place every link for joint angles by joint name (rad)."""
        for link in self.links:
            self.place_link(link, *self.hand.link_pose(link, angles))

    # ---------------------------------------------------------------- queries
    def distance_lower_bound(self, link: str) -> float:
        """Bounding-sphere lower bound of the link-to-object distance, m (cheap, no fcl)."""
        lo = self.links[link]
        c = lo.world_centre
        best = math.inf
        for part in self.parts:
            d = math.sqrt((c[0] - part.cx) ** 2 + (c[1] - part.cy) ** 2 + (c[2] - part.cz) ** 2) - lo.radius - part.radius
            best = min(best, d)
        return best

    def link_distance(self, link: str, upper: float = math.inf) -> float:
        """Distance (m) from a placed link to the object, <= 0 when they overlap.

        Parts whose bounding spheres are farther than the best distance so far (or ``upper``)
        are skipped; the result is then a lower bound >= ``upper`` that is still exact below it.
        """
        return self.link_distance_witness(link, upper, False)[0]

    def link_distance_witness(self, link: str, upper: float = math.inf, witness: bool = True,
                              hull_above: float = math.inf):
        """Like :meth:`link_distance`, with the nearest points when ``witness``: returns
        ``(d, p_link, p_object)`` (palm frame; the points are None when unknown, e.g. when
        overlapping, or ``d`` is the bound ``upper``).

        ``hull_above``: a non-convex part whose convex hull is at least this far (m) counts
        with its hull distance, a lower bound of its own (exact below ``hull_above``; the
        object point is then on the hull, whose support plane there also bounds the part);
        its BVH is queried only nearer. Conservative advancement needs no more than a bound.
        """
        lo = self.links[link]
        c = lo.world_centre
        best = upper
        wl = wo = None
        if self.single_convex and len(lo.objects) == 1 and lo.coal_queries[0][0] is not None:
            # the common case (one capsule, one convex part): the loop below, unrolled
            part = self.parts[0]
            if best < math.inf and math.sqrt((c[0] - part.cx) ** 2 + (c[1] - part.cy) ** 2 + (c[2] - part.cz) ** 2) \
                    - lo.radius - part.radius >= best:
                return best, None, None
            res = self._dres
            res.clear()
            d = lo.coal_queries[0][0](lo.coal_tfs[0], part.coal_tf, self._dreq, res)
            if d >= best:
                return best, None, None
            if d <= 0.0 or not witness:
                return d, None, None
            return d, res.getNearestPoint1(), res.getNearestPoint2()
        for part in self.parts:
            lb = math.sqrt((c[0] - part.cx) ** 2 + (c[1] - part.cy) ** 2 + (c[2] - part.cz) ** 2) - lo.radius - part.radius
            if lb >= best:
                continue
            for k, o in enumerate(lo.objects):
                cq = lo.coal_queries[k][part.index]
                if cq is not None:
                    res = self._dres
                    hq = lo.hull_queries[k][part.index]
                    if hq is not None and hull_above < math.inf:
                        res.clear()
                        d = hq(lo.coal_tfs[k], part.coal_tf, self._dreq, res)
                        if d >= best:
                            continue
                        if d >= hull_above:
                            best = d
                            if witness:
                                wl, wo = res.getNearestPoint1(), res.getNearestPoint2()
                            continue
                    res.clear()  # coal only lowers a result's min_distance / nearest points
                    d = cq(lo.coal_tfs[k], part.coal_tf, self._dreq, res)
                    if d < best:
                        best = d
                        if witness:
                            wl, wo = res.getNearestPoint1(), res.getNearestPoint2()
                else:
                    self._sync_fcl(lo)
                    if witness:
                        res = fcl.DistanceResult()
                        d = fcl.distance(o, part.fcl_object, fcl.DistanceRequest(enable_nearest_points=True), res)
                        if d < best:
                            best = d
                            wl, wo = self._fcl_witness(lo.shapes[k], lo.poses[k], res)
                    else:
                        d = fcl.distance(o, part.fcl_object, self._fcl_req, fcl.DistanceResult())
                        if d < best:
                            best = d
                if best <= 0.0:
                    return best, None, None
        return best, wl, wo

    @staticmethod
    def _fcl_witness(shape: LinkShape, pose, res):
        """(link point, object point) of an fcl result, undoing python-fcl 0.7's swapped order:
        the link point of a capsule/sphere lies ``radius`` from its axis (None, None otherwise)."""
        if shape.kind not in ("capsule", "sphere"):
            return None, None
        a, b = res.nearest_points
        (cx, cy, cz), qs = pose
        hx, hy, hz = quat_rotate(qs, (0.0, 0.0, shape.half_length))  # half axis, palm frame
        hh = hx * hx + hy * hy + hz * hz
        r = shape.radius

        def off_surface(x):
            dx, dy, dz = x[0] - cx, x[1] - cy, x[2] - cz
            t = 0.0 if hh <= 0.0 else max(-1.0, min(1.0, (dx * hx + dy * hy + dz * hz) / hh))
            ex, ey, ez = dx - t * hx, dy - t * hy, dz - t * hz
            return abs(math.sqrt(ex * ex + ey * ey + ez * ez) - r)

        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        return (a, b) if off_surface(a) <= off_surface(b) else (b, a)

    def link_contacts(self, link: str, margin: float = DEFAULT_MARGIN) -> list[Contact]:
        """Contacts of one placed link with every object part within ``margin`` (m)."""
        return [c for c, _ in self.link_gaps(link, margin)]

    def link_gaps(self, link: str, margin: float) -> list[tuple[Contact, float]]:
        """Per object part within ``margin`` (m) of one placed link: its contact and the signed
        distance between the two, m (> 0: a gap; < 0: they overlap)."""
        lo = self.links[link]
        c = lo.world_centre
        out: list[tuple[Contact, float]] = []
        for part in self.parts:
            lb = math.sqrt((c[0] - part.cx) ** 2 + (c[1] - part.cy) ** 2 + (c[2] - part.cz) ** 2) - lo.radius - part.radius
            if lb > margin:  # a lower bound of the distance: no contact with this part
                continue
            best: tuple | None = None  # (signed distance, object point, shape index, link point or None)
            for k, o in enumerate(lo.objects):
                cq = lo.coal_queries[k][part.index]
                if cq is not None:
                    res = self._dres
                    res.clear()
                    sd = float(cq(lo.coal_tfs[k], part.coal_tf, self._dreq, res))
                    if sd > margin:
                        continue
                    point = np.array(res.getNearestPoint2(), dtype=float)
                    if best is None or sd < best[0]:
                        best = (sd, point, k, np.array(res.getNearestPoint1(), dtype=float))
                    continue
                self._sync_fcl(lo)
                req = fcl.DistanceRequest(enable_nearest_points=True)
                res = fcl.DistanceResult()
                d = fcl.distance(o, part.fcl_object, req, res)
                if d > margin:
                    continue
                wl = None
                if d > 0.0:
                    wl, point = self._fcl_witness(lo.shapes[k], lo.poses[k], res)
                    if point is None:
                        cand = [np.asarray(x, dtype=float) for x in res.nearest_points]
                        on = [nearest_surface_point_planes(x, part.planes).distance for x in cand]
                        point = cand[int(np.argmin(on))]
                    sd = float(d)
                else:
                    creq = fcl.CollisionRequest(num_max_contacts=64, enable_contact=True)
                    cres = fcl.CollisionResult()
                    if fcl.collide(o, part.fcl_object, creq, cres) == 0:
                        # touching exactly (distance 0) without an overlap fcl reports
                        point = np.asarray(res.nearest_points[0], dtype=float)
                        sd = 0.0
                    else:
                        deepest = max(cres.contacts, key=lambda c: c.penetration_depth)
                        point = np.asarray(deepest.pos, dtype=float)
                        sd = -float(deepest.penetration_depth)
                if best is None or sd < best[0]:
                    best = (sd, point, k, wl)
            if best is None:
                continue
            sd, point, k, wl = best
            nl = shape_normal(lo.shapes[k], lo.poses[k], point, wl, sd)
            axis = None
            sh = lo.shapes[k]
            if sh.kind == "capsule" and part.prim is not None:
                (cx, cy, cz), qs = lo.poses[k]
                hx, hy, hz = quat_rotate(qs, (0.0, 0.0, sh.half_length))
                axis = ((cx - hx, cy - hy, cz - hz), (cx + hx, cy + hy, cz + hz))
            out.append((self.surface_contact(link, part.index, point, sd, nl, axis), sd))
        return out

    def surface_contact(self, link: str, part: int, point, sd: float = 0.0, link_normal=None,
                        link_axis=None) -> Contact:
        """The contact of ``link`` with object part ``part`` at its nearest ``point`` there (palm
        frame; ``sd``: their signed distance, m), depth ``max(0, -sd)``.

        Face and feature come from the part's triangles (:func:`nearest_surface_point_planes`),
        or from an analytic part's own surface (:func:`primitive_surface`, face -1). The normal
        is the face's at a face; at an edge or a vertex, where the object has no one normal, it
        is ``link_normal`` (the link's outward surface normal at its nearest point, towards the
        object: the direction between the two nearest points, see :func:`shape_normal`) when
        given and the two are not overlapping deeper than :data:`LINK_NORMAL_DEPTH` (a deep
        overlap has no nearest points: its coal witness is a penetration point), else the mean
        of the faces meeting there. ``link_axis``: a capsule link's axis ends (palm frame, m);
        at a cylinder's rim the nearest points are then polished (:func:`rim_nearest`), as a
        GJK witness on a curved edge is only converged to its tolerance."""
        p = self.parts[part]
        if p.prim is not None:
            x, n, feature = primitive_surface(p.prim, np.asarray(point, dtype=float), ON_SURFACE_TOL)
            face = -1
            if feature == "edge" and link_axis is not None and sd >= -LINK_NORMAL_DEPTH:
                x, link_normal = rim_nearest(p.prim, x, *link_axis)
        else:
            sp = nearest_surface_point_planes(point, p.planes)
            x, n, feature, face = sp.point, sp.inward_normal, sp.feature, sp.face
        if feature != "face" and link_normal is not None and sd >= -LINK_NORMAL_DEPTH:
            lx, ly, lz = (float(v) for v in link_normal)
            nn = math.sqrt(lx * lx + ly * ly + lz * lz)
            if nn > 0.0:
                n = np.array((lx / nn, ly / nn, lz / nn))
        return Contact(point=x, normal=n, finger=self.finger_of_link.get(link, "palm"),
                       link=link, face=face, depth=max(0.0, -sd), part=part, feature=feature)

    def contacts(self, links: Iterable[str] | None = None, margin: float = DEFAULT_MARGIN) -> list[Contact]:
        """Contacts of the placed links (all by default, palm included) with the object."""
        out: list[Contact] = []
        for link in (self.links if links is None else links):
            out += self.link_contacts(link, margin)
        return out


def contacts_at(scene: ContactScene, angles: Mapping[str, float], links: Iterable[str] | None = None,
                margin: float = DEFAULT_MARGIN) -> list[Contact]:
    """Contacts of the hand at joint angles by joint name (rad) with the scene's object."""
    scene.place_angles(angles)
    return scene.contacts(links, margin)
