"""Where an object can sit in the open hand: the hand's grasp region and the object's extents.

The open hand (fold 0, palm frame, REP 103): the palm box faces -z, the fingers lie straight
along +x and close toward -z and back toward the palm, the thumb hangs under the palm near the
wrist and closes toward +x. An object can be presented below the palm (``z`` under the palm's
and the open fingers' lowest point) and in front of the thumb (``x`` beyond the thumb's farthest
point toward the fingers). :class:`GraspRegion` holds those bounds and the hand's aperture;
:func:`repair` pushes a presentation out of the palm and the thumb the way a palm pushes a
presented object (straight along -z, then +x), so a search spends no evaluation on an overlap
it can see from the bounds alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from handgrasp_ros.contacts.contact_query import analytic_shape
from handgrasp_ros.objects.body import GraspObject

#: Clearance kept by :func:`repair` between the object and the open hand, m.
REPAIR_CLEARANCE = 3e-4


@dataclass(frozen=True)
class GraspRegion:
    """Bounds of the open hand in the palm frame, m.

    Attributes:
        z_top: the highest z an object may reach under the palm and the open fingers.
        x_thumb: the thumb's largest x (its side facing the fingers).
        thumb_y: (min, max) y of the thumb's collision capsules.
        thumb_z_bottom: the lowest z of the open thumb.
        finger_y: (min, max) y of the four fingers' capsules.
        finger_x_tip: the largest x of the open fingers.
        aperture_m: the hand's maximum opening: the largest distance from the open thumb's
            tip to a finger's open tip, m.
    """

    z_top: float
    x_thumb: float
    thumb_y: tuple[float, float]
    thumb_z_bottom: float
    finger_y: tuple[float, float]
    finger_x_tip: float
    aperture_m: float


def _capsule_points(shape, T_link: np.ndarray) -> tuple[np.ndarray, float]:
    """Palm-frame axis ends of a capsule / sphere / cylinder shape and its radius."""
    from handgrasp_ros.spatial import quat_to_matrix

    Rs = quat_to_matrix(shape.q)
    ends = np.array([[0.0, 0.0, -shape.half_length], [0.0, 0.0, shape.half_length]])
    local = ends @ Rs.T + np.asarray(shape.p)
    return local @ T_link[:3, :3].T + T_link[:3, 3], float(shape.radius)


def grasp_region(kin) -> GraspRegion:
    """The :class:`GraspRegion` of the hand ``kin`` (a :class:`HandKinematics`)."""
    from handgrasp_ros.contacts import solver_for

    hand = solver_for(kin).hand
    poses = hand.link_poses({})
    cfg = kin.config
    z_top = -0.5 * float(cfg.palm_size[2])
    thumb_pts, finger_pts = [], []
    thumb_x, thumb_zb, finger_tip = -math.inf, math.inf, -math.inf
    for link, shapes in hand.shapes.items():
        if link == hand.root:
            continue
        finger = kin.finger_of_link(link)
        for sh in shapes:
            if sh.kind not in ("capsule", "sphere", "cylinder"):
                continue
            pts, r = _capsule_points(sh, poses[link])
            if finger == "thumb":
                thumb_pts.append(pts + [0.0, r, 0.0])
                thumb_pts.append(pts - [0.0, r, 0.0])
                thumb_x = max(thumb_x, float(pts[:, 0].max()) + r)
                thumb_zb = min(thumb_zb, float(pts[:, 2].min()) - r)
            else:
                finger_pts.append(pts + [0.0, r, 0.0])
                finger_pts.append(pts - [0.0, r, 0.0])
                z_top = min(z_top, float(pts[:, 2].min()) - r)
                finger_tip = max(finger_tip, float(pts[:, 0].max()) + r)
    tips = kin.fingertip_positions(np.zeros(kin.n_joints))
    names = [f.name for f in cfg.fingers]
    aperture = 0.0
    if "thumb" in names:
        t = tips[names.index("thumb")]
        aperture = max((float(np.linalg.norm(tips[i] - t)) for i, n in enumerate(names) if n != "thumb"), default=0.0)
    ty = np.vstack(thumb_pts)[:, 1] if thumb_pts else np.zeros(1)
    fy = np.vstack(finger_pts)[:, 1] if finger_pts else np.zeros(1)
    return GraspRegion(
        z_top=float(z_top), x_thumb=float(thumb_x if math.isfinite(thumb_x) else 0.0),
        thumb_y=(float(ty.min()), float(ty.max())), thumb_z_bottom=float(thumb_zb if math.isfinite(thumb_zb) else 0.0),
        finger_y=(float(fy.min()), float(fy.max())), finger_x_tip=float(finger_tip), aperture_m=aperture,
    )


@dataclass(frozen=True)
class ObjectShape:
    """What the planner needs of an object's shape, object frame, m.

    Attributes:
        hull_vertices: convex-hull vertices relative to the centre of mass.
        axes: principal axes (columns), longest extent first.
        extents: extent of the hull along each principal axis.
        min_width: smallest width of the hull (the least distance between two parallel planes
            enclosing it, over the hull's facet normals and the principal axes); of an analytic
            sphere, capsule or cylinder, the solid's own (``2 r``; ``min(2 r, length)``).
    """

    hull_vertices: np.ndarray
    axes: np.ndarray
    extents: np.ndarray
    min_width: float


def object_shape(obj: GraspObject) -> ObjectShape:
    """The :class:`ObjectShape` of ``obj``."""
    pts = np.vstack([np.asarray(p.vertices, dtype=float) for p in obj.collision_parts])
    hull = trimesh.convex.convex_hull(pts)
    v = np.asarray(hull.vertices, dtype=float) - obj.centroid
    cov = v.T @ v / max(1, len(v))
    _, vecs = np.linalg.eigh(cov)
    ext = np.ptp(v @ vecs, axis=0)
    order = np.argsort(-ext)
    axes = vecs[:, order]
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    solid = analytic_shape(obj)
    if solid is not None:  # its contacts are on the solid, not on the tessellation, and its width
        # is closed form: the widths over the default capsule's 8,192 hull facets were a third of its plan
        kind, r, h = solid
        return ObjectShape(v, axes, ext[order], min(2.0 * r, 2.0 * h) if kind == "cylinder" else 2.0 * r)
    normals = np.vstack([np.asarray(hull.face_normals, dtype=float), axes.T])
    # in blocks of normals: the whole (vertices x normals) product of a fine hull is hundreds of
    # MB (4,098 x 8,192 for a capsule's tessellation); the blocks give the same widths, faster
    widths = min(float(np.ptp(v @ normals[i:i + 256].T, axis=0).min()) for i in range(0, len(normals), 256))
    return ObjectShape(v, axes, ext[order], widths)


def repair(c: np.ndarray, R: np.ndarray, shape: ObjectShape, region: GraspRegion,
           clearance: float = REPAIR_CLEARANCE) -> np.ndarray:
    """Centre of mass moved out of the palm (along -z) and out of the thumb (along +x).

    ``c``: palm-frame centre of mass (m), ``R``: rotation palm <- object. The object's hull is
    placed below ``z_top``; then, when it reaches the thumb's y and z range, in front of the
    thumb. Returns the new ``c`` (a copy).
    """
    c = np.array(c, dtype=float)
    v = shape.hull_vertices @ R.T
    hi_z = float(v[:, 2].max())
    if c[2] + hi_z > region.z_top - clearance:
        c[2] = region.z_top - clearance - hi_z
    lo_y, hi_y = c[1] + float(v[:, 1].min()), c[1] + float(v[:, 1].max())
    lo_z = c[2] + float(v[:, 2].min())
    touches_thumb = hi_y > region.thumb_y[0] - clearance and lo_y < region.thumb_y[1] + clearance \
        and lo_z < region.z_top
    lo_x = float(v[:, 0].min())
    if touches_thumb and c[0] + lo_x < region.x_thumb + clearance:
        c[0] = region.x_thumb + clearance - lo_x
    return c
