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

No special cases: with k < 7 frictionless contacts W has k < 7 columns, so either
rank(W) < 6 or W is 6 x 6 invertible and W lambda = 0 forces lambda = 0, which
violates sum(lambda) = 1 (the LP is infeasible).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from handgrasp_ros.grasp.contact_model import LinearCone

#: t* above this (per primitive wrench, after row normalisation) counts as strictly positive.
MARGIN_TOL: float = 1e-9
#: Relative singular-value tolerance of the rank test.
RANK_RTOL: float = 1e-9


def primitive_wrenches(G: np.ndarray, cone: LinearCone, k: int) -> np.ndarray:
    """Primitive contact wrenches W (6, k E): column (i, j) is ``G_i e_j``."""
    d, E = cone.edges.shape
    blocks = G.reshape(6, k, d).transpose(1, 0, 2)  # (k, 6, d)
    return (blocks @ cone.edges).transpose(1, 0, 2).reshape(6, k * E)


def wrench_rank(W: np.ndarray) -> int:
    """Numerical rank of W (singular values above RANK_RTOL x the largest)."""
    if W.size == 0:
        return 0
    s = np.linalg.svd(W, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * max(s[0], 1e-300)))


def force_closure(W: np.ndarray) -> tuple[bool, float]:
    """Force-closure test of primitive wrenches W (6, N).

    Returns:
        ``(is_closure, margin)`` with margin = N t* in [0, 1] (see the module doc);
        margin 0 when the LP is infeasible (origin outside the hull).
    """
    N = W.shape[1]
    if N == 0:
        return False, 0.0
    # Row-normalise (an invertible linear map of wrench space: same lambda, better LP).
    scale = np.linalg.norm(W, axis=1)
    Ws = W / np.where(scale > 0, scale, 1.0)[:, None]
    rank_ok = wrench_rank(Ws) == 6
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
