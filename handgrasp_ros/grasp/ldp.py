"""Exact small dense QPs of the grasp analysis: equality elimination + LDP via NNLS.

Problem (f in R^n, here n = d k <= ~25):

    min_f  (delta / 2) ||f||^2 + c' f    s.t.   G f = b,   H f <= 0

Method (Lawson & Hanson, "Solving Least Squares Problems", 1974, ch. 23):

1. SVD ``G = U S V'``; rank r (singular values above ``RANK_RTOL`` x the largest). If b
   has a component outside range(G) larger than ``RANGE_TOL`` x ||b||, the problem is
   infeasible (the certificate is that component y: ``y' G = 0``, ``y' b != 0``).
2. Every solution of ``G f = b`` is ``f = f0 + Z z`` with ``f0 = V_r S_r^-1 U_r' b``
   and Z an orthonormal basis of null(G) (``Z' f0 = 0``). The objective becomes
   ``(1 / (2 delta)) ||x||^2 + const`` with ``x = delta z + Z' c``: a *least-distance
   problem* ``min ||x|| s.t. C x >= e`` with ``C = -H Z``, ``e = H p`` and
   ``p = delta f0 - Z Z' c``.
3. The LDP is solved exactly (finite active-set method) as the NNLS
   ``min_{u >= 0} ||[C'; e'] u - (0, ..., 0, 1)||``: with residual r, ``x = -r_{1:m} / r_{m+1}``;
   a zero residual is a Farkas certificate of infeasibility (``C' u = 0``, ``e' u = 1``).
   Lawson-Hanson's NNLS (:mod:`~handgrasp_ros.grasp.nnls`, compiled) does this in microseconds.

The answer is exact up to floating point (no ADMM tolerances); callers still verify
residual and constraints in numpy and fall back to OSQP if the check fails. The
problem is scaled first (b by ||b||, c by ||c||) so that the NNLS residual threshold
``INFEASIBLE_RNORM`` is scale-free: it declares infeasible only problems whose scaled
optimum would exceed ~1e9 (i.e. contact forces > 1e9 x the load).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from handgrasp_ros.grasp.nnls import nnls

#: Relative singular-value threshold for rank(G).
RANK_RTOL: float = 1e-10
#: Relative size of the component of b outside range(G) that makes G f = b infeasible.
RANGE_TOL: float = 1e-9
#: NNLS residual below this (scaled problem) = the LDP is infeasible (Farkas certificate).
INFEASIBLE_RNORM: float = 1e-9


@dataclass(frozen=True)
class ExactSolution:
    """x (n,), status ``solved`` / ``primal infeasible`` / ``failed``, active count, wall time."""

    x: np.ndarray
    status: str
    active: int
    solve_time_s: float
    active_rows: np.ndarray | None = None


def polish(G: np.ndarray, b: np.ndarray, H: np.ndarray, sol: ExactSolution, also: np.ndarray | None = None) -> np.ndarray:
    """Project ``sol.x`` onto ``{G f = b, H_A f = 0}`` (A = its active rows, plus the rows
    ``also``), min-norm step.

    The least-tension problem recovers f from the LDP variable with a 1/delta (~1e6)
    amplification of round-off; this step makes the equality and active rows exact to
    the round-off of |f| again while moving f by that round-off only. A row the amplified
    round-off pushed just past 0 (``H_j x ~ 1e-8 |x|``) is weakly active at the optimum:
    passing it in ``also`` projects onto it as well.
    """
    rows = sol.active_rows if sol.active_rows is not None else np.zeros(0, dtype=int)
    if also is not None and also.size:
        rows = np.union1d(rows, also)
    Hr = H[rows]
    M = np.vstack((G, Hr.toarray() if hasattr(Hr, "toarray") else Hr))
    rhs = np.concatenate((b, np.zeros(rows.size)))
    step = np.linalg.lstsq(M, M @ sol.x - rhs, rcond=None)[0]
    return sol.x - step


def _nullspace(G: np.ndarray):
    """(U_r, s_r, V_r, Z) of G: range basis, singular values, row-space basis, null-space basis."""
    U, s, Vt = np.linalg.svd(G, full_matrices=True)
    r = int(np.count_nonzero(s > RANK_RTOL * max(float(s[0]), 1e-300))) if s.size else 0
    return U[:, :r], s[:r], Vt[:r].T, Vt[r:].T


class NullspaceCache:
    """Remembers the SVD of the last G (same contact set, new load: no new SVD)."""

    def __init__(self) -> None:
        self._entry: tuple | None = None  # (key, value), replaced atomically (thread-safe)

    def get(self, G: np.ndarray):
        key = G.tobytes() + bytes(str(G.shape), "ascii")
        entry = self._entry
        if entry is not None and entry[0] == key:
            return entry[1]
        val = _nullspace(G)
        self._entry = (key, val)
        return val


_NS = NullspaceCache()


def solve_qp(G: np.ndarray, b: np.ndarray, H: np.ndarray, c: np.ndarray | None = None,
             delta: float = 1.0) -> ExactSolution:
    """Solve ``min (delta/2)||f||^2 + c'f  s.t.  G f = b, H f <= 0`` exactly (module doc).

    Args:
        G: (6, n) equality matrix; b: (6,) right-hand side.
        H: (m, n) inequality rows (``H f <= 0``), dense or scipy.sparse (the block-diagonal
            cone rows are sparse: memory linear in the contact count).
        c: (n,) linear cost (None: pure min-norm); delta: > 0 weight of the quadratic.

    Returns:
        :class:`ExactSolution`; ``status == "failed"`` only on a numerical breakdown.
    """
    t0 = time.perf_counter()
    n = G.shape[1]
    bn = math.sqrt(float(b @ b))
    if c is None:
        cn = 0.0
    else:
        cn = math.sqrt(float(c @ c))
    if bn == 0.0 and cn == 0.0:
        return ExactSolution(np.zeros(n), "solved", 0, time.perf_counter() - t0)
    bs = b / bn if bn > 0 else b
    Ur, sr, Vr, Z = _NS.get(G)
    # b in range(G)? (always, when G has full row rank: Ur is then square orthogonal)
    Utb = Ur.T @ bs
    if Ur.shape[1] < Ur.shape[0]:
        out = bs - Ur @ Utb if Ur.shape[1] else bs
        if math.sqrt(float(out @ out)) > RANGE_TOL:
            return ExactSolution(np.full(n, np.nan), "primal infeasible", 0, time.perf_counter() - t0)
    f0 = Vr @ (Utb / sr) if sr.size else np.zeros(n)
    if c is None or cn == 0.0:
        dl, cs = 1.0, None
        p = f0
    else:
        # scaled: f = bn * g; objective bn * (c_hat' g + (delta bn / (2 cn)) ||g||^2) * cn
        dl = delta * bn / cn if bn > 0 else delta / cn
        cs = c / cn
        p = dl * f0 - Z @ (Z.T @ cs)
    nz = Z.shape[1]
    if nz == 0:
        g = p / dl
        ok = bool(np.all(H @ g <= INFEASIBLE_RNORM * max(1.0, float(np.abs(g).max()))))
        x = g * bn if bn > 0 else g
        return ExactSolution(x if ok else np.full(n, np.nan), "solved" if ok else "primal infeasible", n,
                             time.perf_counter() - t0)
    C = -np.asarray(H @ Z)  # (m, nz)
    e = np.asarray(H @ p).reshape(-1)  # (m,)
    E = np.empty((nz + 1, C.shape[0]))
    E[:nz] = C.T
    E[nz] = e
    rhs = np.zeros(nz + 1)
    rhs[nz] = 1.0
    try:
        u, rnorm, info = nnls(E, rhs, 10 * E.shape[1])
    except Exception:  # pragma: no cover - compiled NNLS breakdown
        return ExactSolution(np.full(n, np.nan), "failed", 0, time.perf_counter() - t0)
    if info != 1:
        return ExactSolution(np.full(n, np.nan), "failed", 0, time.perf_counter() - t0)
    if rnorm <= INFEASIBLE_RNORM:
        return ExactSolution(np.full(n, np.nan), "primal infeasible", int(np.count_nonzero(u)),
                             time.perf_counter() - t0)
    r = E @ u - rhs
    if not r[nz] < 0.0:
        return ExactSolution(np.full(n, np.nan), "failed", 0, time.perf_counter() - t0)
    xs = -r[:nz] / r[nz]
    g = (p + Z @ xs) / dl
    x = g * bn if bn > 0 else g
    act = np.nonzero(u > 0)[0]
    return ExactSolution(x, "solved", int(act.size), time.perf_counter() - t0, act)
