"""Shared geometry checks for the contact tests (not a test module)."""

from __future__ import annotations

import math

import numpy as np


def inside_convex(mesh, point) -> bool:
    """True when ``point`` is strictly inside the convex triangle mesh (behind every face plane).

    Independent of trimesh's ``contains`` (which needs the optional rtree package).
    """
    tri = np.asarray(mesh.triangles)
    n = np.asarray(mesh.face_normals)
    return bool(np.all(np.einsum("ij,ij->i", n, np.asarray(point, float) - tri[:, 0]) < 0.0))


def l_shape(pose):
    """A non-convex object: an L of two overlapping boxes (a single mesh part), 0.1 kg."""
    import trimesh

    from handgrasp_ros.objects import from_arrays

    a = trimesh.creation.box(extents=[0.04, 0.06, 0.012])
    b = trimesh.creation.box(extents=[0.012, 0.06, 0.04])
    b.apply_translation([-0.014, 0.0, 0.014])
    m = trimesh.util.concatenate([a, b])
    return from_arrays(m.vertices, m.faces, mass=0.1, pose=pose)


def normal_in_cone(mesh, point, normal, tol: float = 1e-9) -> bool:
    """True when the inward ``normal`` at ``point`` of a convex mesh is a contact normal there:
    its opposite ``u = -normal`` is in the solid's normal cone at ``point``, i.e. ``point``
    maximises ``u . x`` over the solid (every vertex has ``u . (v - point) <= tol``). At a face
    that is the face normal; at an edge or a vertex any direction between the faces' normals."""
    v = np.asarray(mesh.vertices, dtype=float)
    u = -np.asarray(normal, dtype=float)
    return bool(np.max((v - np.asarray(point, float)) @ u) <= tol)


# ---------------------------------------------------------------- exact nearest points (references)
# Written for the tests, independently of handgrasp_ros.contacts: closest points by enumerating
# the candidate critical points (interior stationary point, then every boundary restriction),
# not by Ericson's region branching.
def point_segment_nearest(p, a, b):
    """The point of segment ab nearest p."""
    p, a, b = (np.asarray(x, float) for x in (p, a, b))
    d = b - a
    dd = float(d @ d)
    t = 0.0 if dd == 0.0 else min(1.0, max(0.0, float((p - a) @ d) / dd))
    return a + t * d


def segment_segment_nearest(a0, a1, b0, b1):
    """Nearest points (x on a0a1, y on b0b1) of two segments: the minimum over the stationary
    point of |a(s) - b(t)|^2 in the unit square (if inside) and its four edges."""
    a0, a1, b0, b1 = (np.asarray(x, float) for x in (a0, a1, b0, b1))
    u, v, w = a1 - a0, b1 - b0, a0 - b0
    cands = []
    M = np.array([[u @ u, -(u @ v)], [-(u @ v), v @ v]])
    if abs(np.linalg.det(M)) > 1e-14 * (u @ u) * (v @ v):
        s, t = np.linalg.solve(M, [-(u @ w), v @ w])
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            cands.append((a0 + s * u, b0 + t * v))
    for x in (a0, a1):
        cands.append((x, point_segment_nearest(x, b0, b1)))
    for y in (b0, b1):
        cands.append((point_segment_nearest(y, a0, a1), y))
    return min(cands, key=lambda c: float(np.linalg.norm(c[0] - c[1])))


def point_triangle_nearest(p, a, b, c):
    """The point of triangle abc nearest p: its plane projection when inside, else the nearest
    of the three edges."""
    p, a, b, c = (np.asarray(x, float) for x in (p, a, b, c))
    n = np.cross(b - a, c - a)
    n = n / np.linalg.norm(n)
    q = p - float((p - a) @ n) * n
    inside = all(float(np.cross(y - x, q - x) @ n) >= 0.0 for x, y in ((a, b), (b, c), (c, a)))
    if inside:
        return q
    return min((point_segment_nearest(p, x, y) for x, y in ((a, b), (b, c), (c, a))),
               key=lambda r: float(np.linalg.norm(r - p)))


def segment_mesh_nearest(e0, e1, triangles):
    """Nearest points (on the segment, on the surface) of a segment and a triangle mesh the
    segment does not cross: per triangle, the segment's ends against the triangle and the
    segment against its three edges."""
    best = None
    for a, b, c in np.asarray(triangles, float):
        cands = [(x, point_triangle_nearest(x, a, b, c)) for x in (np.asarray(e0, float), np.asarray(e1, float))]
        cands += [segment_segment_nearest(e0, e1, x, y) for x, y in ((a, b), (b, c), (c, a))]
        for x, y in cands:
            d = float(np.linalg.norm(x - y))
            if best is None or d < best[0]:
                best = (d, x, y)
    return best[1], best[2]


def segment_box_distance(e0, e1, T, size):
    """Distance from a segment (palm frame) to a solid box of edge lengths ``size`` at pose T
    (palm <- box) that the segment does not cross: min over the segment's ends against the box
    (clamped coordinates) and the segment against the box's 12 edges."""
    R, t = np.asarray(T)[:3, :3], np.asarray(T)[:3, 3]
    a, b = R.T @ (np.asarray(e0, float) - t), R.T @ (np.asarray(e1, float) - t)
    h = 0.5 * np.asarray(size, float)
    best = min(float(np.linalg.norm(x - np.clip(x, -h, h))) for x in (a, b))
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    for i in range(8):
        for j in range(i + 1, 8):
            if np.count_nonzero(corners[i] != corners[j]) == 1:  # an edge
                x, y = segment_segment_nearest(a, b, corners[i], corners[j])
                best = min(best, float(np.linalg.norm(x - y)))
    return best


def segment_cylinder_distance(e0, e1, T, radius, length, samples: int = 2001):
    """Distance from a segment to a solid cylinder (axis z of T, centred, ``length`` long), m:
    the point distance ``hypot(max(|z| - l/2, 0), max(rho - r, 0))`` is convex along the
    segment, so dense sampling then a bounded scalar minimisation around the best sample."""
    from scipy.optimize import minimize_scalar

    R, t = np.asarray(T)[:3, :3], np.asarray(T)[:3, 3]
    a, b = R.T @ (np.asarray(e0, float) - t), R.T @ (np.asarray(e1, float) - t)

    def dist(s):
        x = a + s * (b - a)
        return math.hypot(max(abs(x[2]) - 0.5 * length, 0.0), max(math.hypot(x[0], x[1]) - radius, 0.0))

    ss = np.linspace(0.0, 1.0, samples)
    k = int(np.argmin([dist(s) for s in ss]))
    lo, hi = ss[max(k - 1, 0)], ss[min(k + 1, samples - 1)]
    r = minimize_scalar(dist, bounds=(lo, hi), method="bounded", options={"xatol": 1e-14})
    return min(float(r.fun), dist(ss[k]))


def capsule_axis(hand, link, angles):
    """The palm-frame axis ends (e0, e1) and radius of a one-capsule link at joint angles by name."""
    from handgrasp_ros.spatial import quat_mul, quat_rotate

    (sh,) = hand.shapes[link]
    p, q = hand.link_pose(link, angles)
    c = np.asarray(p) + np.asarray(quat_rotate(q, sh.p))
    h = np.asarray(quat_rotate(quat_mul(q, sh.q), (0.0, 0.0, sh.half_length)))
    return c - h, c + h, sh.radius
