"""Grasp quality measures on the primitive contact wrenches.

Torques are made commensurate with forces by a characteristic length L (m, given by
the caller; default the object radius): ``w_scaled = [f; tau / L]``, and every
measure here is computed on scaled wrenches (reported as ``torque_scale_m``).

* Ferrari-Canny epsilon, L1 version (GraspIt's "Epsilon"; Ferrari & Canny 1992):
  the radius of the largest ball about the origin inside Q = conv{w_ij} of the primitive
  wrenches (cone edges with unit normal force), i.e. ``eps = min_u h_Q(u)`` over unit u,
  attained at the facet of Q nearest the origin; 0 when the origin is not strictly inside
  (not force closure). Units: N (a unit of total normal force resists any scaled wrench
  of norm eps). Computed exactly without the whole 6-D hull (see
  :func:`ferrari_canny_epsilon`).
* Wrench-space volume: the 6-D volume of Q (N^6 in scaled units): needs the whole hull,
  so it is computed only when asked.
* sigma_min: the smallest singular value of the scaled grasp map diag(1,1,1,1/L,1/L,1/L) G.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

# Facets whose support value exceeds their offset by less than this (relative) are final.
_SUPPORT_RTOL = 1e-12
# Nearest facets tested per round: more adds points faster, fewer keeps the hull small.
_FACETS_PER_ROUND = 6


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


def _hull_points(W: np.ndarray, L: float) -> np.ndarray:
    """Scaled wrenches as (N, 6) points, each once (first occurrence, in order).

    Duplicates (mu = 0 cone edges, coincident contacts) do not change the hull.
    """
    P = scale_wrenches(W, L).T
    _, first = np.unique(P, axis=0, return_index=True)
    return P[np.sort(first)] if first.size < P.shape[0] else P


def _full_hull(P: np.ndarray) -> ConvexHull | None:
    # "Q0" (no pre-merging) is ~3x faster on these degenerate point sets (each contact's
    # edges are coplanar in wrench space); qhull reports a precision error rather than
    # a wrong hull, and then the default merged hull ("Qx") is used.
    for options in ("Q0", None):
        try:
            return ConvexHull(P, qhull_options=options)
        except QhullError:
            continue
    return None


def _nearest_facet_epsilon(P: np.ndarray) -> float | None:
    """``min_u max_k P_k . u`` by growing the hull of a subset of P (EPA-like); None if qhull fails.

    For any subset S, conv(S) is inside conv(P); if the facet of conv(S) nearest the
    origin (unit normal n, offset d) has no point of P beyond it (h_P(n) = d), then
    eps(P) <= h_P(n) = d = eps(S) <= eps(P): exact. Otherwise the points of P furthest
    beyond the nearest few facets join S and the hull grows incrementally. The final
    hull has ~20 of 40 points: ~1/10 of the facets of the whole hull.
    """
    n = P.shape[0]
    S = np.unique(np.concatenate([P.argmax(axis=0), P.argmin(axis=0)]))
    in_S = np.zeros(n, dtype=bool)
    in_S[S] = True
    if S.size < 7:  # six axis extremes can coincide; any 7 distinct points start a 6-D hull
        extra = np.flatnonzero(~in_S)[: 7 - S.size]
        in_S[extra] = True
    try:
        hull = ConvexHull(P[in_S], qhull_options="Q0", incremental=True)
    except QhullError:
        return None
    try:
        while True:
            E = hull.equations
            d = -E[:, -1]  # unit normals: n . x - d <= 0 inside
            k = min(_FACETS_PER_ROUND, d.size)
            near = np.argpartition(d, k - 1)[:k]
            near = near[np.argsort(d[near])]
            support = P @ E[near, :-1].T  # (points, facets)
            beyond = support - d[near] > _SUPPORT_RTOL * (1.0 + np.abs(d[near]))
            if not beyond[:, 0].any():
                return float(d[near[0]])
            furthest = np.unique(support[:, beyond.any(axis=0)].argmax(axis=0))
            new = furthest[~in_S[furthest]]
            if new.size == 0:  # only round-off beyond: the subset already holds them all
                return float(d[near[0]])
            in_S[new] = True
            hull.add_points(P[new])
    except QhullError:
        return None
    finally:
        hull.close()


def ferrari_canny_epsilon(W: np.ndarray, L: float) -> float:
    """Ferrari-Canny L1 epsilon of the primitive wrenches W (6, N), torques scaled by L.

    0 when the origin is not strictly inside their hull or they do not span 6-D.
    """
    P = _hull_points(W, L)
    if P.shape[0] < 7:
        return 0.0
    eps = _nearest_facet_epsilon(P)
    if eps is None:  # degenerate subset: the whole hull decides
        hull = _full_hull(P)
        if hull is None:
            return 0.0
        eps = float((-hull.equations[:, -1]).min())
    return max(eps, 0.0)


def wrench_hull_volume(W: np.ndarray, L: float) -> float:
    """6-D volume of the hull of the scaled primitive wrenches W (6, N); 0 if not 6-D."""
    P = _hull_points(W, L)
    if P.shape[0] < 7:
        return 0.0
    hull = _full_hull(P)
    return 0.0 if hull is None else float(hull.volume)
