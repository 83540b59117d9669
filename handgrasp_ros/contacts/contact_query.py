"""Contacts between the hand and an object at one configuration, with python-fcl.

:class:`ContactScene` caches the fcl objects of the hand links (from the URDF, see
:mod:`~handgrasp_ros.contacts.hand_geometry`) and of every collision part of one
:class:`~handgrasp_ros.objects.GraspObject`; a query only moves the link objects. Object parts
that are convex become ``fcl.Convex`` (fast GJK), others ``fcl.BVHModel``.

Per (link, part) pair within ``margin`` of touching, :meth:`ContactScene.contacts` gives one
:class:`~handgrasp_ros.contacts.contact.Contact` in the palm frame:

* separated or touching (fcl distance >= 0): the nearest point on the object and the distance;
  python-fcl 0.7 returns the nearest points of some pairs (capsule/mesh, mesh/convex) in
  swapped order and a sphere's in its local frame, so the object point is taken as the
  candidate lying on the object's surface (checked against the part's triangles);
* penetrating: fcl collide; the deepest contact's position projected onto the object surface,
  and its penetration depth (fcl's per-triangle estimate for a BVH: an upper-bound-like
  figure, not the exact depth; first contacts are found touching, with depth 0).

The face, the feature (face/edge/vertex) and the inward normal come from the part's triangles
at that point (:func:`~handgrasp_ros.contacts.surface.nearest_surface_point`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import fcl
import numpy as np
import trimesh

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.contacts.hand_geometry import HandGeometry, LinkShape, Quat, Vec, quat_from_matrix, quat_mul, quat_rotate
from handgrasp_ros.contacts.surface import nearest_surface_point
from handgrasp_ros.hand.config import FINGER_NAMES
from handgrasp_ros.objects.body import GraspObject

#: Contacts are reported for link/part pairs closer than this, m.
DEFAULT_MARGIN = 1e-4


@dataclass
class _Part:
    index: int
    fcl_object: fcl.CollisionObject
    convex: bool
    centre: np.ndarray  # bounding sphere centre, palm frame, m
    radius: float  # bounding sphere radius, m
    triangles: np.ndarray  # (F, 3, 3) palm frame
    normals: np.ndarray  # (F, 3) outward, palm frame


@dataclass
class _LinkObjects:
    link: str
    shapes: list[LinkShape]
    objects: list[fcl.CollisionObject]
    centre: Vec  # bounding sphere centre, link frame, m
    radius: float  # bounding sphere radius, m
    world_centre: Vec = (0.0, 0.0, 0.0)  # bounding sphere centre, palm frame, m (as placed)


def part_geometry(mesh: trimesh.Trimesh, use_convex: bool = False) -> tuple[fcl.CollisionGeometry, bool]:
    """The fcl geometry of one object part (object frame) and whether it is convex.

    Always a BVH (see the module docstring); ``use_convex=True`` gives an ``fcl.Convex``.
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


def _bounding_sphere(shapes: Sequence[LinkShape]) -> tuple[Vec, float]:
    if len(shapes) == 1 and shapes[0].kind in ("capsule", "sphere", "cylinder"):
        s = shapes[0]
        r = s.half_length + s.radius if s.kind == "capsule" else math.hypot(s.half_length, s.radius)
        return s.p, r
    return (0.0, 0.0, 0.0), max(s.reach for s in shapes)


class ContactScene:
    """The hand's links and one object as fcl objects, for distance and contact queries.

    Args:
        hand: the hand's collision geometry.
        obj: the object (its pose is read now; call :meth:`set_object_pose` when it moves).
        finger_of_link: link name -> finger name (``palm`` for the palm); by default the part
            of the link name before the first ``_`` when that is a finger name.
    """

    def __init__(self, hand: HandGeometry, obj: GraspObject, finger_of_link: Mapping[str, str] | None = None) -> None:
        self.hand = hand
        self.obj = obj
        self.links: dict[str, _LinkObjects] = {}
        for link, shapes in hand.shapes.items():
            objs = [fcl.CollisionObject(s.geometry, fcl.Transform()) for s in shapes]
            c, r = _bounding_sphere(shapes)
            self.links[link] = _LinkObjects(link, shapes, objs, c, r)
        self.finger_of_link = dict(finger_of_link) if finger_of_link is not None else {
            l: (l.split("_")[0] if l.split("_")[0] in FINGER_NAMES else "palm") for l in hand.shapes
        }
        self._geoms = [part_geometry(p) for p in obj.collision_parts]
        self.parts: list[_Part] = []
        self.set_object_pose(obj.pose)
        self.place_link(hand.root, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))

    # ---------------------------------------------------------------- object
    def set_object_pose(self, pose: np.ndarray) -> None:
        """Move the object to ``pose`` (T_palm_object, 4x4); the fcl geometry is reused."""
        T = np.asarray(pose, dtype=float)
        R, t = T[:3, :3], T[:3, 3]
        self.pose = T.copy()
        tf = fcl.Transform(R, t)
        parts = []
        for i, (mesh, (geom, convex)) in enumerate(zip(self.obj.collision_parts, self._geoms)):
            v = np.asarray(mesh.vertices) @ R.T + t
            tri = v[np.asarray(mesh.faces)]
            normals = np.asarray(mesh.face_normals) @ R.T
            lo, hi = v.min(axis=0), v.max(axis=0)
            centre = 0.5 * (lo + hi)
            radius = float(np.linalg.norm(v - centre, axis=1).max())
            parts.append(_Part(i, fcl.CollisionObject(geom, tf), convex, centre, radius, tri, normals))
        self.parts = parts

    # ---------------------------------------------------------------- links
    def place_link(self, link: str, p: Vec, q: Quat) -> None:
        """Put a link's fcl objects at the link pose palm <- link (p in m, quaternion q)."""
        lo = self.links.get(link)
        if lo is None:
            return
        for s, o in zip(lo.shapes, lo.objects):
            d = quat_rotate(q, s.p)
            o.setTranslation(np.array((p[0] + d[0], p[1] + d[1], p[2] + d[2])))
            o.setQuatRotation(np.array(quat_mul(q, s.q)))
        c = quat_rotate(q, lo.centre)
        lo.world_centre = (p[0] + c[0], p[1] + c[1], p[2] + c[2])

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
            pc = part.centre
            d = math.sqrt((c[0] - pc[0]) ** 2 + (c[1] - pc[1]) ** 2 + (c[2] - pc[2]) ** 2) - lo.radius - part.radius
            best = min(best, d)
        return best

    def link_distance(self, link: str, upper: float = math.inf) -> float:
        """Distance (m) from a placed link to the object, <= 0 when they overlap.

        Parts whose bounding spheres are farther than the best distance so far (or ``upper``)
        are skipped; the result is then a lower bound >= ``upper`` that is still exact below it.
        """
        lo = self.links[link]
        c = lo.world_centre
        best = upper
        req = fcl.DistanceRequest()
        for part in self.parts:
            pc = part.centre
            lb = math.sqrt((c[0] - pc[0]) ** 2 + (c[1] - pc[1]) ** 2 + (c[2] - pc[2]) ** 2) - lo.radius - part.radius
            if lb >= best:
                continue
            for o in lo.objects:
                d = fcl.distance(o, part.fcl_object, req, fcl.DistanceResult())
                if d < best:
                    best = d
                if best <= 0.0:
                    return best
        return best

    def link_contacts(self, link: str, margin: float = DEFAULT_MARGIN) -> list[Contact]:
        """Contacts of one placed link with every object part within ``margin`` (m)."""
        lo = self.links[link]
        finger = self.finger_of_link.get(link, "palm")
        out: list[Contact] = []
        for part in self.parts:
            best: tuple[float, np.ndarray] | None = None  # (signed distance, object point)
            for o in lo.objects:
                req = fcl.DistanceRequest(enable_nearest_points=True)
                res = fcl.DistanceResult()
                d = fcl.distance(o, part.fcl_object, req, res)
                if d > margin:
                    continue
                if d > 0.0:
                    cand = [np.asarray(x, dtype=float) for x in res.nearest_points]
                    on = [nearest_surface_point(x, part.triangles, part.normals).distance for x in cand]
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
                    best = (sd, point)
            if best is None:
                continue
            sd, point = best
            sp = nearest_surface_point(point, part.triangles, part.normals)
            out.append(Contact(point=sp.point, normal=sp.inward_normal, finger=finger, link=link,
                               face=sp.face, depth=max(0.0, -sd), part=part.index, feature=sp.feature))
        return out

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
