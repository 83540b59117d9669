"""Force problems on a friction cone by Clarabel: the exact Coulomb cone (SOCP) and the robust pyramid solve.

The cones are those of ``friction_cone`` (:class:`~handgrasp_ros.grasp.friction_cone.ExactCone`,
:class:`~handgrasp_ros.grasp.friction_cone.PyramidCone`). Both problems of the analysis, in
Clarabel's form ``min 1/2 x'Px + q'x  s.t.  A x + s = b, s in K`` (Goulart & Chen 2024,
"Clarabel: An interior-point solver for conic programs with quadratic objectives"):

    min-norm:      min 1/2 ||f||^2                     s.t.  G f = -w_ext,  f_c in K_c
    least tension: min c'f + (delta / 2) ||f||^2        s.t.  G f = -w_ext,  f_c in K_c,  R f >= 0

K_c is the exact cone (a second-order cone of dimension 3 plus linear rows) or, for the
robust pyramid solve (the last resort behind NNLS and OSQP, see ``equilibrium``), the
pyramid rows ``A_cone f_c <= 0``. The data are scaled like ``ldp.solve_qp`` (forces by
``||w_ext||``, the linear cost by ``||c||``) so that the solver's tolerances are relative.
Clarabel is a primal-dual interior-point method: it has no warm start and no state between
calls, so the same data give the same answer.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from handgrasp_ros.grasp.friction_cone import ExactCone, PyramidCone, pyramid_conic_rows

#: Clarabel settings: tight gaps (the answers are verified in numpy afterwards).
CLARABEL_SETTINGS: dict = dict(verbose=False, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10,
                               tol_infeas_abs=1e-10, tol_infeas_rel=1e-10, max_iter=200)
#: Further attempts, in order, when Clarabel stops without an answer (InsufficientProgress,
#: NumericalError, MaxIterations): without Ruiz equilibration, then with more static
#: regularisation. Deterministic: the same data take the same path.
CLARABEL_RETRIES: tuple[dict, ...] = (dict(equilibrate_enable=False), dict(static_regularization_constant=1e-7))


@dataclass(frozen=True)
class ConicSolution:
    """What Clarabel returned: x (n,) in the caller's units, status (``solved``,
    ``primal infeasible`` or ``failed: <Clarabel status>``), iterations, wall time (s)."""

    x: np.ndarray
    status: str
    iterations: int
    solve_time_s: float


def solve_conic(G: np.ndarray, w_ext: np.ndarray, cone: PyramidCone | ExactCone, *, R: np.ndarray | None = None,
                c: np.ndarray | None = None, delta: float = 1.0) -> ConicSolution:
    """Solve the min-norm (``c`` None) or least-tension problem of the module doc with Clarabel.

    Args:
        G: (6, d k) grasp map; w_ext: (6,) external wrench (N, N m).
        cone: every contact's cone (its ``dim`` is d): the exact cone or the pyramid.
        R: (n_fingers, d k) cable tension rows ``T = R f`` (constraint ``T >= 0``), with ``c``.
        c: (d k,) linear cost (the sum of R's rows); delta: weight of 1/2 ||f||^2 with c.

    Returns:
        :class:`ConicSolution` in the caller's units.
    """
    import clarabel

    t0 = time.perf_counter()
    n = G.shape[1]
    k = n // cone.dim
    w = np.asarray(w_ext, dtype=float).reshape(6)
    bn = math.sqrt(float(w @ w))
    if c is not None:
        cn = math.sqrt(float(c @ c))
    else:
        cn = 0.0
    if bn == 0.0 and cn == 0.0:
        return ConicSolution(np.zeros(n), "solved", 0, time.perf_counter() - t0)
    sc = bn if bn > 0 else 1.0  # f = sc g
    # objective in g: min-norm 1/2 ||g||^2; tension (c/cn)'g + (delta sc / (2 cn)) ||g||^2
    if c is None or cn == 0.0:
        P = sp.identity(n, format="csc")
        q = np.zeros(n)
    else:
        P = sp.identity(n, format="csc") * (delta * sc / cn)
        q = np.asarray(c, dtype=float) / cn
    rows, cols, vals, m_cone, cones = (cone.conic_rows(k) if isinstance(cone, ExactCone)
                                       else pyramid_conic_rows(cone, k))
    Gs = sp.coo_matrix(G)
    A_rows = [Gs.row]
    A_cols = [Gs.col]
    A_vals = [Gs.data]
    b = [-w / sc]
    all_cones = [clarabel.ZeroConeT(6)]
    A_rows.append(np.asarray(rows, dtype=int) + 6)
    A_cols.append(np.asarray(cols, dtype=int))
    A_vals.append(np.asarray(vals, dtype=float))
    b.append(np.zeros(m_cone))
    all_cones += cones
    m = 6 + m_cone
    if R is not None and R.shape[0]:
        Rs = sp.coo_matrix(-np.asarray(R, dtype=float))
        A_rows.append(Rs.row + m)
        A_cols.append(Rs.col)
        A_vals.append(Rs.data)
        b.append(np.zeros(R.shape[0]))
        all_cones.append(clarabel.NonnegativeConeT(R.shape[0]))
        m += R.shape[0]
    A = sp.csc_matrix((np.concatenate(A_vals), (np.concatenate(A_rows), np.concatenate(A_cols))), shape=(m, n))
    bb = np.concatenate(b)
    iters = 0
    for extra in ({},) + CLARABEL_RETRIES:
        settings = clarabel.DefaultSettings()
        for key, val in {**CLARABEL_SETTINGS, **extra}.items():
            setattr(settings, key, val)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = clarabel.DefaultSolver(P, q, A, bb, all_cones, settings).solve()
        st = str(sol.status).split(".")[-1]
        iters += int(sol.iterations)
        if st in ("Solved", "AlmostSolved", "PrimalInfeasible", "AlmostPrimalInfeasible"):
            break
    dt = time.perf_counter() - t0
    if st in ("Solved", "AlmostSolved"):
        return ConicSolution(np.asarray(sol.x, dtype=float) * sc, "solved", iters, dt)
    if st in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
        return ConicSolution(np.full(n, np.nan), "primal infeasible", iters, dt)
    return ConicSolution(np.full(n, np.nan), f"failed: Clarabel {st}", iters, dt)
