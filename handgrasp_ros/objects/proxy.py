"""A coarser collision proxy of a large mesh object, for the planner's search.

The cost of one grasp evaluation grows with the object's triangles (the per-pose transform of
every triangle, the compiled search's leaves, the surface queries): a 20,000-triangle mesh
costs ~30x a YCB convex decomposition. :func:`collision_proxy` gives an object with the same
mass, centre of mass, characteristic length and pose but at most ``target`` triangles, on
which the planner searches; every candidate it keeps is evaluated again on the full mesh
(:func:`~handgrasp_ros.planning.plan_grasps`), so the verdicts and tensions it reports are the
full mesh's.

How each part is simplified:

* a convex part: the convex hull of its vertices clustered on a grid (exactly convex, so it
  stays a coal convex part, queried with GJK on far fewer vertices);
* a non-convex part: vertex clustering (Rossignac and Borrel 1993, "Multi-resolution 3D
  approximations for rendering complex scenes"): the vertices in one cubic cell of side ``h``
  become their mean, triangles left with two corners in one cell are dropped. It keeps the
  concavities a convex hull would fill (a hull would put contacts in the air over them), needs
  no dependency beyond numpy, is linear in the triangles, and moves no vertex farther than the
  cell's diagonal ``sqrt(3) h`` (the proxy's ``cell_m``). Quadric decimation keeps curved
  surfaces closer for the same count but needs a compiled library this package does not ship;
  the confirmation on the full mesh is what makes the reported numbers exact either way.

Analytic primitives never get a proxy (their contacts use the closed-form surface, not their
tessellation), nor do objects already within ``above`` triangles (YCB's decompositions, the
polyhedra): their plans are unchanged.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import trimesh

from handgrasp_ros.objects.body import GraspObject

#: Objects with more collision triangles than this plan on a proxy.
PROXY_ABOVE_TRIANGLES = 4000

#: Most triangles of a proxy (over all its parts).
PROXY_TRIANGLES = 2000

#: Analytic kinds: their contact surface is closed form, never the tessellation.
_ANALYTIC = ("sphere", "capsule", "cylinder")


@dataclass(frozen=True)
class Proxy:
    """A collision proxy: ``obj`` (same mass properties and pose as the full object, fewer
    triangles), ``triangles`` (its count), ``full_triangles`` (the full object's) and
    ``cell_m`` (the largest grid cell used, m: no proxy vertex is farther than ``sqrt(3)``
    times it from a vertex of the full part it replaces)."""

    obj: GraspObject
    triangles: int
    full_triangles: int
    cell_m: float

    def to_dict(self) -> dict:
        return {"triangles": self.triangles, "full_triangles": self.full_triangles, "cell_m": self.cell_m}


def cluster_vertices(mesh: trimesh.Trimesh, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertex clustering of ``mesh`` on a grid of cell ``h`` (m): ``(vertices, faces)``, each
    cell's vertices replaced by their mean, degenerate and repeated triangles dropped (the first
    winding of a repeated triangle kept)."""
    v = np.asarray(mesh.vertices, dtype=float)
    f = np.asarray(mesh.faces, dtype=np.int64)
    cells = np.floor((v - v.min(axis=0)) / h).astype(np.int64)
    _, cluster, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    cluster = cluster.ravel()
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, cluster, v)
    nv = sums / counts[:, None]
    nf = cluster[f]
    keep = (nf[:, 0] != nf[:, 1]) & (nf[:, 1] != nf[:, 2]) & (nf[:, 0] != nf[:, 2])
    nf = nf[keep]
    _, first = np.unique(np.sort(nf, axis=1), axis=0, return_index=True)
    return nv, nf[np.sort(first)]


def _simplify(mesh: trimesh.Trimesh, target: int) -> tuple[trimesh.Trimesh, float]:
    """``mesh`` with at most ``target`` triangles (see the module docstring) and the cell used, m."""
    convex = bool(mesh.is_convex)

    def build(h: float) -> trimesh.Trimesh:
        v, f = cluster_vertices(mesh, h)
        if convex:
            return trimesh.convex.convex_hull(v)
        out = trimesh.Trimesh(vertices=v, faces=f, process=True)
        out.update_faces(out.nondegenerate_faces())
        return out

    lo, hi = 0.0, float(np.max(mesh.extents))
    best, best_h = None, hi
    for _ in range(24):  # bisection on the cell: the finest that fits the target
        h = 0.5 * (lo + hi)
        m = build(h)
        if 4 <= len(m.faces) <= target:
            best, best_h, hi = m, h, h
        elif len(m.faces) > target:
            lo = h
        else:
            hi = h
    if best is None:
        best, best_h = build(hi), hi
    return best, best_h


def collision_proxy(obj: GraspObject, above: int = PROXY_ABOVE_TRIANGLES, target: int = PROXY_TRIANGLES) -> Proxy | None:
    """A :class:`Proxy` of ``obj`` with at most ``target`` triangles when it has more than
    ``above`` collision triangles and is not an analytic primitive; None otherwise."""
    full = sum(len(p.faces) for p in obj.collision_parts)
    if full <= above or (obj.kind in _ANALYTIC and len(obj.collision_parts) == 1):
        return None
    parts, cell = [], 0.0
    for p in obj.collision_parts:
        share = max(12, int(target * len(p.faces) / full))
        if len(p.faces) <= share:
            parts.append(p)
            continue
        m, h = _simplify(p, share)
        parts.append(m)
        cell = max(cell, h)
    proxy = dataclasses.replace(obj, name=f"{obj.name} (proxy)", collision_parts=parts)
    for cached in ("volume", "characteristic_length"):  # the full object's, not the proxy's
        proxy.__dict__[cached] = getattr(obj, cached)
    return Proxy(proxy, sum(len(p.faces) for p in parts), full, cell)


__all__ = ["Proxy", "collision_proxy", "cluster_vertices", "PROXY_ABOVE_TRIANGLES", "PROXY_TRIANGLES"]
