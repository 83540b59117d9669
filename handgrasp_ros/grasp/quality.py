"""Grasp quality measures on the primitive contact wrenches.

Torques are made commensurate with forces by a characteristic length L (m, given by
the caller; default the object radius): ``w_scaled = [f; tau / L]``, and every
measure here is computed on scaled wrenches (reported as ``torque_scale_m``).

* Ferrari-Canny epsilon, L1 version (GraspIt's "Epsilon"; Ferrari & Canny 1992):
  the radius of the largest ball about the origin inside conv{w_ij} of the primitive
  wrenches (cone edges with unit normal force), ``eps = min_facets(-offset)`` of the
  qhull hull; 0 when the origin is not strictly inside (not force closure). Units: N
  (a unit of total normal force resists any scaled wrench of norm eps).
* Wrench-space volume: the 6-D volume of that hull (N^6 in scaled units).
* sigma_min: the smallest singular value of the scaled grasp map diag(1,1,1,1/L,1/L,1/L) G.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError


@dataclass(frozen=True)
class QualityResult:
    """Epsilon (N, scaled), hull volume (scaled), sigma_min (scaled G), L (m)."""

    epsilon: float
    volume: float
    sigma_min: float
    torque_scale_m: float


def scale_wrenches(W: np.ndarray, L: float) -> np.ndarray:
    """``[f; tau / L]`` for each column of W (6, N)."""
    Ws = np.array(W, dtype=float, copy=True)
    Ws[3:] /= L
    return Ws


def sigma_min(G: np.ndarray, L: float) -> float:
    """Smallest singular value of the torque-scaled G (0 for rank < 6)."""
    if G.shape[1] < 6:
        return 0.0
    return float(np.linalg.svd(scale_wrenches(G, L), compute_uv=False)[-1])


def epsilon_and_volume(W: np.ndarray, L: float) -> tuple[float, float]:
    """Ferrari-Canny L1 epsilon and hull volume of the scaled primitive wrenches W (6, N).

    Returns ``(0, 0)`` when the wrenches do not span a 6-D hull (qhull fails).
    """
    P = scale_wrenches(W, L).T
    # Exact reduction: duplicate primitive wrenches (mu = 0 cone edges, coincident contacts)
    # do not change the hull; qhull only sees each point once (first occurrence, in order).
    _, first = np.unique(P, axis=0, return_index=True)
    if first.size < P.shape[0]:
        P = P[np.sort(first)]
    if P.shape[0] < 7:
        return 0.0, 0.0
    # "Q0" (no pre-merging) is ~3x faster on these degenerate point sets (each contact's
    # edges are coplanar in wrench space); qhull reports a precision error rather than
    # a wrong hull, and then the default merged hull ("Qx") is used.
    try:
        hull = ConvexHull(P, qhull_options="Q0")
    except QhullError:
        try:
            hull = ConvexHull(P)
        except QhullError:
            return 0.0, 0.0
    dist = -hull.equations[:, -1]  # normal . x + offset <= 0 inside, unit normals
    eps = float(dist.min())
    return max(eps, 0.0), float(hull.volume)
