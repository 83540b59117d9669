"""Force problems on the exact Coulomb cone (SOCP) and the robust pyramid solve, both by Clarabel.

The exact cone of contact c, local coordinates ``f_c = (f_n, f_t1, f_t2[, m_n])``:

    sqrt(f_t1^2 + f_t2^2) <= mu f_n,   f_n >= 0,   (soft finger)  |m_n| <= gamma f_n

(Coulomb's law, e.g. Prattichizzo & Trinkle, Springer Handbook of Robotics, ch. 28,
eq. 28.8; the soft-finger torsion bound of Murray, Li & Sastry 1994, sec. 5.2, decoupled
as in ``contact_model``). The linearised pyramid of ``friction_cone`` is inscribed in it,
so every force the pyramid admits the exact cone admits too: "holds" and "within the
limit" on the pyramid stay true on the exact cone, while "cannot hold" and "over the
limit" can be artefacts of the linearisation; those are the verdicts the analysis
confirms here (``analysis.analyse_grasp``, ``cone="pyramid"``).

Both problems of the analysis, in Clarabel's form ``min 1/2 x'Px + q'x  s.t.  A x + s = b,
s in K`` (Goulart & Chen 2024, "Clarabel: An interior-point solver for conic programs
with quadratic objectives"):

    min-norm:      min 1/2 ||f||^2                     s.t.  G f = -w_ext,  f_c in K_c
    least tension: min c'f + (delta / 2) ||f||^2        s.t.  G f = -w_ext,  f_c in K_c,  R f >= 0

K_c is the exact cone above (a second-order cone of dimension 3 plus linear rows) or,
for the robust pyramid solve (the last resort behind NNLS and OSQP, see
``equilibrium``), the pyramid rows ``A_cone f_c <= 0``. The data are scaled like
``ldp.solve_qp`` (forces by ``||w_ext||``, the linear cost by ``||c||``) so that the
solver's tolerances are relative. Clarabel is a primal-dual interior-point method: it
has no warm start and no state between calls, so the same data give the same answer.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

#: Largest violation of an exact-cone row accepted, relative to the largest force component.
EXACT_CONE_TOL_REL: float = 1e-7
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


def exact_cone_violation(f_local: np.ndarray, mu: float, gamma: float | None) -> float:
    """Largest violation (N / N m) of the exact cone rows by forces ``f_local`` (k, d)."""
    fl = np.asarray(f_local, dtype=float)
    d = fl.shape[1]
    v = -fl[:, 0]
    if d >= 3:
        v = np.maximum(v, np.hypot(fl[:, 1], fl[:, 2]) - mu * fl[:, 0])
    if d == 4:
        v = np.maximum(v, np.abs(fl[:, 3]) - float(gamma) * fl[:, 0])
    return float(v.max()) if v.size else 0.0


def _cone_blocks(k: int, d: int, mu: float, gamma: float | None, pyramid_A: np.ndarray | None):
    """Rows (A_K, b_K = 0) and Clarabel cones of the per-contact constraints ``s = -A_K x in K``.

    Built block by block (sparse, linear in k), never as a dense Kronecker product.
    """
    import clarabel

    rows, cols, vals = [], [], []
    cones = []
    r = 0

    def add(entries, n_rows, cone):
        nonlocal r
        for i, j, v in entries:
            rows.append(r + i)
            cols.append(j)
            vals.append(v)
        r += n_rows
        cones.append(cone)

    for c in range(k):
        o = c * d
        if pyramid_A is not None:
            Ac = np.asarray(pyramid_A, dtype=float)
            nz = np.nonzero(Ac)
            add([(int(i), o + int(j), float(Ac[i, j])) for i, j in zip(*nz)], Ac.shape[0],
                clarabel.NonnegativeConeT(Ac.shape[0]))
            continue
        lin = [(0, o, -1.0)]  # f_n >= 0
        n_lin = 1
        if d == 4:  # gamma f_n - m_n >= 0, gamma f_n + m_n >= 0
            lin += [(1, o, -float(gamma)), (1, o + 3, 1.0), (2, o, -float(gamma)), (2, o + 3, -1.0)]
            n_lin = 3
        add(lin, n_lin, clarabel.NonnegativeConeT(n_lin))
        if d >= 3:
            if mu > 0.0:  # (mu f_n, f_t1, f_t2) in the second-order cone
                add([(0, o, -float(mu)), (1, o + 1, -1.0), (2, o + 2, -1.0)], 3, clarabel.SecondOrderConeT(3))
            else:  # mu = 0: no friction at all (an SOC with an empty interior would stall the solver)
                add([(0, o + 1, 1.0), (1, o + 2, 1.0)], 2, clarabel.ZeroConeT(2))
    return rows, cols, vals, r, cones


def solve_conic(G: np.ndarray, w_ext: np.ndarray, d: int, mu: float, gamma: float | None = None, *,
                pyramid_A: np.ndarray | None = None, R: np.ndarray | None = None, c: np.ndarray | None = None,
                delta: float = 1.0) -> ConicSolution:
    """Solve the min-norm (``c`` None) or least-tension problem of the module doc with Clarabel.

    Args:
        G: (6, d k) grasp map; w_ext: (6,) external wrench (N, N m).
        d: force components per contact (1, 3, 4); mu: friction coefficient; gamma: soft-finger
            torsional coefficient, m (d = 4).
        pyramid_A: per-contact pyramid rows ``A_cone`` (rows, d): solve on the pyramid instead of
            the exact cone.
        R: (n_fingers, d k) cable tension rows ``T = R f`` (constraint ``T >= 0``), with ``c``.
        c: (d k,) linear cost (the sum of R's rows); delta: weight of 1/2 ||f||^2 with c.

    Returns:
        :class:`ConicSolution` in the caller's units.
    """
    import clarabel

    t0 = time.perf_counter()
    n = G.shape[1]
    k = n // d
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
    rows, cols, vals, m_cone, cones = _cone_blocks(k, d, float(mu), gamma, pyramid_A)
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
