"""Where a point lies on a triangle mesh: nearest triangle, feature (face / edge / vertex), normal.

All arrays are in one frame (the palm frame in practice), metres. The inward normal of a
contact is minus the mean outward normal of the distinct face planes meeting at the point:
one plane -> ``face``, two -> ``edge``, three or more -> ``vertex``. At a sharp vertex the plain
mean can lean outside one of the faces; then the min-norm point of the convex hull of the face
normals is used instead (the "most central" average: every face normal has a positive dot
product with it, so a small step along the inward normal enters a convex solid). That mean is
the object's side only: a contact's normal at an edge or a vertex is the touching link's
surface normal (:meth:`~handgrasp_ros.contacts.contact_query.ContactScene.surface_contact`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

try:  # the candidate search compiled (contacts/_geometry.c, built by setup.py)
    from handgrasp_ros.contacts import _geometry
except ImportError:  # installed without a C compiler: the same search in Python
    _geometry = None

#: Points within this distance (m) of a triangle count as lying on it (feature detection).
ON_SURFACE_TOL = 1e-7

#: Two face normals whose dot product exceeds this are the same plane (coplanar triangles).
SAME_PLANE_DOT = 1.0 - 1e-6


@dataclass(frozen=True)
class SurfacePoint:
    """The nearest surface point of a mesh to a query point.

    Attributes:
        point: nearest point on the surface, (3,), m.
        face: index of a nearest triangle: the lowest-numbered one of those within the
            on-surface tolerance of the point (at an edge or a vertex every adjacent
            triangle is nearest; this choice does not depend on round-off).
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
    face = int(on.min()) if on.size else k  # canonical: the lowest-numbered face meeting at x
    face = face if idx is None else int(idx[face])
    return SurfacePoint(point=x, face=face, distance=float(d[k]), feature=feature, inward_normal=-n)


def _min_norm_in_hull(normals: np.ndarray) -> np.ndarray:
    """The point of the convex hull of the rows of ``normals`` closest to the origin."""
    from scipy.optimize import nnls

    rho = 1e3
    A = np.vstack([normals.T, rho * np.ones(len(normals))])
    b = np.concatenate([np.zeros(3), [rho]])
    w, _ = nnls(A, b)
    return normals.T @ (w / w.sum())


# ------------------------------------------------------------------------ plain-float fast path
@dataclass(frozen=True)
class MeshPlanes:
    """A mesh prepared for :func:`nearest_surface_point_planes`: the face planes ``n . x = offset``
    as arrays, optional triangle bounds, and the packed rows of the compiled search. The float
    tuples of the pure-Python search (:attr:`triangles`, :attr:`normals`, :attr:`offset_list`)
    are built on first use only: the compiled search never needs them, and building them was
    ~80 % of the cost of preparing a mesh, once per object pose."""

    triangle_array: np.ndarray  # (F, 3, 3)
    normal_array: np.ndarray  # (F, 3)
    offsets: np.ndarray  # (F,)
    bounds: tuple[np.ndarray, np.ndarray] | None = None  # (large meshes only)
    packed: np.ndarray | None = None  # (F, 17): triangle, normal, offset, bounding sphere (compiled search)

    @cached_property
    def triangles(self) -> tuple:
        """Per face ``((ax, ay, az), (bx, by, bz), (cx, cy, cz))``, floats."""
        return tuple(tuple(tuple(v) for v in t) for t in self.triangle_array.tolist())

    @cached_property
    def normals(self) -> tuple:
        """Per face ``(nx, ny, nz)``, floats."""
        return tuple(tuple(x) for x in self.normal_array.tolist())

    @cached_property
    def offset_list(self) -> tuple:
        """The offsets as floats."""
        return tuple(self.offsets.tolist())


def mesh_planes(tri: np.ndarray, face_normals: np.ndarray,
                bounds: tuple[np.ndarray, np.ndarray] | None = None) -> MeshPlanes:
    """The :class:`MeshPlanes` of triangles ``tri`` (F, 3, 3) with outward unit ``face_normals``."""
    tri = np.asarray(tri, dtype=float)
    n = np.ascontiguousarray(face_normals, dtype=float)
    off = np.einsum("ij,ij->i", n, tri[:, 0])
    if bounds is None:
        bounds = triangle_bounds(tri)
    packed = np.ascontiguousarray(np.hstack([tri.reshape(-1, 9), n, off[:, None], bounds[0], bounds[1][:, None]]))
    return MeshPlanes(tri, n, off, bounds if len(tri) > 64 else None, packed)


def _closest_on_triangle(px: float, py: float, pz: float, t) -> tuple[float, float, float]:
    """Nearest point to p on triangle t: :func:`closest_points_on_triangles` for one triangle
    (same regions, same precedence: vertex c, b, a, then edge bc, ac, ab, then the interior)."""
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    bpx, bpy, bpz = px - bx, py - by, pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    cpx, cpy, cpz = px - cx, py - cy, pz - cz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0 and d5 <= d6:
        return cx, cy, cz
    if d3 >= 0 and d4 <= d3:
        return bx, by, bz
    if d1 <= 0 and d2 <= 0:
        return ax, ay, az
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return bx + t_bc * (cx - bx), by + t_bc * (cy - by), bz + t_bc * (cz - bz)
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        t_ac = d2 / (d2 - d6)
        return ax + t_ac * acx, ay + t_ac * acy, az + t_ac * acz
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        t_ab = d1 / (d1 - d3)
        return ax + t_ab * abx, ay + t_ab * aby, az + t_ab * abz
    denom = va + vb + vc
    if denom == 0.0:  # a degenerate triangle: no interior
        return math.nan, math.nan, math.nan
    v = vb / denom
    w = vc / denom
    return ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w


def nearest_surface_point_planes(p, mesh: MeshPlanes, tol: float = ON_SURFACE_TOL,
                                 compiled: bool = True) -> SurfacePoint:
    """:func:`nearest_surface_point` on a prepared mesh, measuring only the few triangles that
    can matter: a triangle's plane distance ``|n . p - offset|`` (and, with bounds, its
    bounding-sphere distance) is a lower bound of its distance to ``p``; the nearest triangle and
    every triangle within ``tol`` of the nearest point lie within ``ub + tol`` of ``p``, ``ub``
    the distance to any one triangle, so only the triangles with a lower bound up to that are
    measured (the same answer as :func:`nearest_surface_point`, up to rounding). The search runs
    compiled (``_geometry.nearest_on_mesh``) unless ``compiled=False`` or it is not built."""
    px, py, pz = (float(c) for c in p)
    if compiled and _geometry is not None and mesh.packed is not None:
        k, x, best, on = _geometry.nearest_on_mesh(mesh.packed, (px, py, pz), tol)
    else:
        k, x, best, on = _nearest_candidates(px, py, pz, mesh, tol)
    if k < 0:  # every candidate degenerate: the reference path
        return nearest_surface_point(np.array((px, py, pz)), mesh.triangle_array, mesh.normal_array, tol)
    return _surface_point(mesh, k, x, best, on)


def _nearest_candidates(px: float, py: float, pz: float, mesh: MeshPlanes, tol: float) -> tuple:
    """``(k, x, d, on)``: the nearest triangle k, point x and distance d, and the faces whose
    nearest point lies within tol of x (in face order); k = -1 when all candidates are degenerate."""
    tris = mesh.triangles
    normals = mesh.normals
    if mesh.bounds is None:  # small mesh: plain floats throughout
        offs = mesh.offset_list
        lb = [abs(n[0] * px + n[1] * py + n[2] * pz - o) for n, o in zip(normals, offs)]
        k0 = min(range(len(lb)), key=lb.__getitem__)
    else:
        pa = np.array((px, py, pz))
        c, r = mesh.bounds
        lba = np.maximum(np.abs(mesh.normal_array @ pa - mesh.offsets), np.sqrt(((c - pa) ** 2).sum(axis=1)) - r)
        k0 = int(np.argmin(lba))
    qx, qy, qz = _closest_on_triangle(px, py, pz, tris[k0])
    ub = math.sqrt((qx - px) ** 2 + (qy - py) ** 2 + (qz - pz) ** 2)
    if not math.isfinite(ub):
        cand = range(len(tris))
    else:
        thr = ub + 2.0 * tol + 1e-12 * (1.0 + ub)
        cand = [f for f, x in enumerate(lb) if x <= thr] if mesh.bounds is None else np.flatnonzero(lba <= thr).tolist()
    qs = []
    best, k, x = math.inf, -1, (0.0, 0.0, 0.0)
    for f in cand:
        q = _closest_on_triangle(px, py, pz, tris[f])
        d = math.sqrt((q[0] - px) ** 2 + (q[1] - py) ** 2 + (q[2] - pz) ** 2)
        qs.append((f, q))
        if d < best:
            best, k, x = d, f, q
    t2 = tol * tol
    x0, x1, x2 = x
    on = [f for f, q in qs if (q[0] - x0) ** 2 + (q[1] - x1) ** 2 + (q[2] - x2) ** 2 <= t2]
    return k, x, best, on


def _surface_point(mesh: MeshPlanes, k: int, x, best: float, on) -> SurfacePoint:
    """The feature and inward normal at x from the distinct planes of the faces ``on``."""
    normals = mesh.normal_array
    planes: list = []
    nx = ny = nz = 0.0
    for f in on:
        n = tuple(normals[f].tolist())
        for m in planes:
            if n[0] * m[0] + n[1] * m[1] + n[2] * m[2] > SAME_PLANE_DOT:
                break
        else:
            planes.append(n)
            nx += n[0]
            ny += n[1]
            nz += n[2]
    np_ = len(planes)
    feature = "face" if np_ <= 1 else ("edge" if np_ == 2 else "vertex")
    if np_ > 2 and min(m[0] * nx + m[1] * ny + m[2] * nz for m in planes) <= 0.0:
        nx, ny, nz = _min_norm_in_hull(np.array(planes)).tolist()
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    if norm > 0:
        nrm = np.array((-nx / norm, -ny / norm, -nz / norm))
    else:
        nrm = -normals[k]
    face = min(on) if on else k  # canonical: the lowest-numbered face meeting at x
    return SurfacePoint(point=np.array(x), face=face, distance=best, feature=feature, inward_normal=nrm)
