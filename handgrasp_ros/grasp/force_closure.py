"""Force closure: the grasp can resist every external wrench.

A grasp is force closure iff the primitive contact wrenches ``w_ij = G_i e_j``
(e_j the edges of contact i's linearised cone; frictionless: the normal) positively
span R^6, i.e. (Murray, Li & Sastry 1994, Prop. 5.2 / Mishra, Schwartz & Sharir 1987)

    rank(W) = 6   AND   exists lambda > 0 (strictly) with  W lambda = 0.

The second condition is the LP (HiGHS via scipy.optimize.linprog)

    max t   s.t.   W lambda = 0,  sum(lambda) = 1,  lambda_ij >= t,  lambda >= 0,

and the origin is strictly inside conv(W) iff rank(W) = 6 and t* > 0. The reported
``margin = N t*`` (N primitive wrenches) lies in [0, 1]: 1 means the origin is the
centroid of the primitive wrenches, 0 that it is on the hull's boundary or outside.
The margin is invariant under any invertible linear map of wrench space (so under
the torque scale L); it is a certificate of closure, not a metric quality (use epsilon).

Fast exact path (``force_closure``): the NNLS ``min_{mu >= 0} ||W (1 + mu)||`` (scipy's
compiled Lawson-Hanson, ~50-100 us for 40 wrenches). Closure iff rank 6 and some
``lambda >= 1`` has ``W lambda = 0`` (scale any strictly positive null vector), i.e. iff
that residual is zero. Either outcome is turned into a certificate and *verified*:

* closure: ``lambda = 1 + mu`` projected exactly onto null(W); verified when
  ``||W lambda||`` is at round-off level and ``t = min(lambda) / sum(lambda) > MARGIN_TOL``
  (then the LP optimum ``t* >= t > MARGIN_TOL``);
* no closure: the residual ``r = W lambda != 0`` satisfies ``w_j . r >= 0`` for every
  primitive wrench (NNLS optimality): every wrench lies in one closed half-space, so the
  origin is not strictly inside; verified when ``min_j w_j . r >= -CERT_TOL ||r|| ||w_j||``.

When neither certificate verifies (the origin within round-off of the hull's boundary)
the exact LP above decides. The reported margin is then ``N t`` of the certificate
(closure) -- a certified lower bound of the LP margin ``N t*``, in (0, 1], 1 iff the
origin is the centroid of the primitive wrenches -- or 0 (no closure). Like ``N t*`` it
only depends on the row-normalised W, so it is invariant under the torque scale L.

No special cases: with k < 7 frictionless contacts W has k < 7 columns, so either
rank(W) < 6 or W is 6 x 6 invertible and W lambda = 0 forces lambda = 0, which
violates sum(lambda) = 1 (the LP is infeasible).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linprog

from handgrasp_ros.grasp.friction_cone import PyramidCone
from handgrasp_ros.grasp.nnls import nnls

#: t* above this (per primitive wrench, after row normalisation) counts as strictly positive.
MARGIN_TOL: float = 1e-9
#: Relative singular-value tolerance of the rank test.
RANK_RTOL: float = 1e-9
#: Relative tolerance of the certificate checks (round-off level for these sizes).
CERT_TOL: float = 1e-12
_EPS1E3: float = 1e3 * float(np.finfo(float).eps)


def primitive_wrenches(G: np.ndarray, cone: PyramidCone, k: int) -> np.ndarray:
    """Primitive contact wrenches W (6, k E): column (i, j) is ``G_i e_j``."""
    d, E = cone.edges.shape
    blocks = G.reshape(6, k, d).transpose(1, 0, 2)  # (k, 6, d)
    return (blocks @ cone.edges).transpose(1, 0, 2).reshape(6, k * E)


def wrench_rank(W: np.ndarray) -> int:
    """Numerical rank of W (singular values above RANK_RTOL x the largest)."""
    if W.size == 0:
        return 0
    s = np.linalg.svd(W, compute_uv=False)
    return int(np.count_nonzero(s > RANK_RTOL * max(s[0], 1e-300)))


def force_closure(W: np.ndarray) -> tuple[bool, float]:
    """Force-closure test of primitive wrenches W (6, N).

    Returns:
        ``(is_closure, margin)`` with margin in [0, 1] (see the module doc); margin 0
        when the origin is not strictly inside the hull of the (rank-6 or not) wrenches.
    """
    return force_closure_rank(W)[:2]


def _normalise(W: np.ndarray) -> np.ndarray:
    scale = np.sqrt(np.einsum("ij,ij->i", W, W))
    if scale.all():
        return W / scale[:, None]
    return W / np.where(scale > 0, scale, 1.0)[:, None]


def force_closure_rank(W: np.ndarray) -> tuple[bool, float, int]:
    """:func:`force_closure` plus the rank of the row-normalised W (one SVD for both)."""
    N = W.shape[1]
    if N == 0:
        return False, 0.0, 0
    # Row-normalise (an invertible linear map of wrench space: same lambda, better conditioned).
    Ws = _normalise(W)
    U, s, Vt = np.linalg.svd(Ws, full_matrices=False)
    rank = int(np.count_nonzero(s > RANK_RTOL * max(s[0], 1e-300)))
    rank_ok = rank == 6
    verdict = certify(Ws, U, s, Vt, rank)
    if verdict is None:
        fc, margin = _force_closure_lp(Ws, rank_ok)
        return fc, margin, rank
    fc, t = verdict
    return bool(rank_ok and fc), (t * N if fc else 0.0), rank


def certify(Ws: np.ndarray, U=None, s=None, Vt=None, rank=None) -> tuple[bool, float] | None:
    """NNLS + verified certificate (module doc): ``(True, t)``, ``(False, 0)`` or None (undecided).

    ``(True, t)`` means a verified strictly positive null vector with ``min / sum = t``
    (the origin is in the relative interior of the hull; closure needs rank 6 as well).
    """
    N = Ws.shape[1]
    if U is None:
        U, s, Vt = np.linalg.svd(Ws, full_matrices=False)
        rank = int(np.count_nonzero(s > RANK_RTOL * max(s[0], 1e-300)))
    b = -Ws.sum(axis=1)
    try:
        mu, rnorm, info = nnls(Ws, b, 10 * N)
    except Exception:  # pragma: no cover - compiled NNLS breakdown
        return None
    if info != 1:
        return None
    lam = 1.0 + mu
    # closure certificate: project lambda exactly onto null(W) (the row space is Vt[:rank])
    V = Vt[:rank]
    lam_p = lam - (V @ lam) @ V
    rp = Ws @ lam_p
    res = math.sqrt(float(rp @ rp))
    lmin = float(lam_p.min())
    if lmin > 0 and res <= _EPS1E3 * float(np.abs(Ws).sum(axis=1).max()) * float(lam_p.max()):
        t = lmin / float(lam_p.sum())
        if t > MARGIN_TOL:
            return True, t
    r = Ws @ lam
    rn = math.sqrt(float(r @ r))
    # no-closure certificate: all primitive wrenches in the half-space {w . r >= 0}
    if rn > 0:
        wn = np.sqrt(np.einsum("ij,ij->j", Ws, Ws))
        g = Ws.T @ r
        if float((g + CERT_TOL * rn * wn).min()) >= 0.0 and rn > 1e6 * np.finfo(float).eps * float(np.sqrt(N)):
            return False, 0.0
    return None


def _force_closure_lp(Ws: np.ndarray, rank_ok: bool) -> tuple[bool, float]:
    """The exact LP of the module doc (HiGHS via scipy), on row-normalised W."""
    N = Ws.shape[1]
    # variables x = (lambda_1..lambda_N, t); minimise -t.
    c = np.zeros(N + 1)
    c[-1] = -1.0
    A_eq = np.zeros((7, N + 1))
    A_eq[:6, :N] = Ws
    A_eq[6, :N] = 1.0
    b_eq = np.zeros(7)
    b_eq[6] = 1.0
    A_ub = np.hstack((-np.eye(N), np.ones((N, 1))))  # t - lambda_j <= 0
    b_ub = np.zeros(N)
    bounds = [(0.0, None)] * N + [(None, 1.0)]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    if res.status != 0:
        return False, 0.0
    t = float(res.x[-1])
    margin = max(0.0, t * N)
    return bool(rank_ok and t > MARGIN_TOL), margin
