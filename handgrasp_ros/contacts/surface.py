"""Where a point lies on a triangle mesh: nearest triangle, feature (face / edge / vertex), normal.

All arrays are in one frame (the palm frame in practice), metres. The inward normal of a
contact is minus the mean outward normal of the distinct face planes meeting at the point:
one plane -> ``face``, two -> ``edge``, three or more -> ``vertex``. At a sharp vertex the plain
mean can lean outside one of the faces; then the min-norm point of the convex hull of the face
normals is used instead (the "most central" average: every face normal has a positive dot
product with it, so a small step along the inward normal enters a convex solid).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Points within this distance (m) of a triangle count as lying on it (feature detection).
ON_SURFACE_TOL = 1e-7

#: Two face normals whose dot product exceeds this are the same plane (coplanar triangles).
SAME_PLANE_DOT = 1.0 - 1e-6


@dataclass(frozen=True)
class SurfacePoint:
    """The nearest surface point of a mesh to a query point.

    Attributes:
        point: nearest point on the surface, (3,), m.
        face: index of the nearest triangle.
        distance: distance from the query point, m.
        feature: ``face``, ``edge`` or ``vertex``.
        inward_normal: unit normal pointing into the solid, (3,).
    """

    point: np.ndarray
    face: int
    distance: float
    feature: str
    inward_normal: np.ndarray


def closest_points_on_triangles(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Nearest point to ``p`` (3,) on each triangle of ``tri`` (F, 3, 3): (F, 3).

    Ericson, Real-Time Collision Detection 5.1.5, vectorised over the triangles.
    """
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
        out = a + ab * v[:, None] + ac * w[:, None]  # interior
        # edges
        t_ab = d1 / (d1 - d3)
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        out[m] = a[m] + t_ab[m, None] * ab[m]
        t_ac = d2 / (d2 - d6)
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        out[m] = a[m] + t_ac[m, None] * ac[m]
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        m = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        out[m] = b[m] + t_bc[m, None] * (c[m] - b[m])
    # vertices
    m = (d1 <= 0) & (d2 <= 0)
    out[m] = a[m]
    m = (d3 >= 0) & (d4 <= d3)
    out[m] = b[m]
    m = (d6 >= 0) & (d5 <= d6)
    out[m] = c[m]
    return out


def triangle_bounds(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per triangle of ``tri`` (F, 3, 3) a bounding sphere: centres (F, 3) and radii (F,)."""
    c = tri.mean(axis=1)
    return c, np.linalg.norm(tri - c[:, None, :], axis=2).max(axis=1)


def nearest_surface_point(p: np.ndarray, tri: np.ndarray, face_normals: np.ndarray,
                          tol: float = ON_SURFACE_TOL,
                          bounds: tuple[np.ndarray, np.ndarray] | None = None) -> SurfacePoint:
    """The nearest point of a mesh (triangles ``tri`` (F, 3, 3), outward unit ``face_normals``
    (F, 3)) to ``p``, with its feature and inward normal (see the module docstring).

    ``bounds`` (:func:`triangle_bounds` of ``tri``) lets large meshes skip the triangles that
    cannot be nearest nor within ``tol`` of the nearest point (same result, less work)."""
    p = np.asarray(p, dtype=float)
    idx = None
    if bounds is not None and len(tri) > 64:
        c, r = bounds
        dc = np.linalg.norm(c - p, axis=1)
        ub = float(np.min(np.linalg.norm(tri[:, 0] - p, axis=1)))  # a vertex (on the surface) lies this close
        # a triangle within tol of the nearest point x lies within |x - p| + tol <= ub + tol of p
        idx = np.flatnonzero(dc - r <= ub + 2.0 * tol)
        tri, face_normals = tri[idx], face_normals[idx]
    q = closest_points_on_triangles(p, tri)
    d = np.linalg.norm(q - p, axis=1)
    k = int(np.argmin(d))
    x = q[k]
    on = np.flatnonzero(np.linalg.norm(q - x, axis=1) <= tol)
    planes: list[np.ndarray] = []
    for f in on:
        n = face_normals[f]
        if not any(float(n @ m) > SAME_PLANE_DOT for m in planes):
            planes.append(n)
    feature = "face" if len(planes) <= 1 else ("edge" if len(planes) == 2 else "vertex")
    n = np.sum(planes, axis=0) if planes else face_normals[k]
    if len(planes) > 2 and min(float(m @ n) for m in planes) <= 0.0:
        n = _min_norm_in_hull(np.array(planes))
    norm = float(np.linalg.norm(n))
    n = n / norm if norm > 0 else face_normals[k]
    face = k if idx is None else int(idx[k])
    return SurfacePoint(point=x, face=face, distance=float(d[k]), feature=feature, inward_normal=-n)


def _min_norm_in_hull(normals: np.ndarray) -> np.ndarray:
    """The point of the convex hull of the rows of ``normals`` closest to the origin."""
    from scipy.optimize import nnls

    rho = 1e3
    A = np.vstack([normals.T, rho * np.ones(len(normals))])
    b = np.concatenate([np.zeros(3), [rho]])
    w, _ = nnls(A, b)
    return normals.T @ (w / w.sum())
