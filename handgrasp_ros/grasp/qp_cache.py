"""Re-usable OSQP problems with a fixed sparsity pattern.

OSQP's Python ``setup`` costs ~250 us (DESIGN.md, "The platform"), its ``solve`` of a
5-contact force QP 30-60 us. A :class:`FixedPatternQP` is set up once per problem
*shape* (contact model, number of contacts, facets, finger grouping) and afterwards
only ``update``-d: new matrix values via ``Ax``/``Px`` (same pattern, explicit zeros
kept), new ``q``, ``l``, ``u``; OSQP warm-starts from the previous solution.

Problem form (OSQP): ``min 1/2 x' P x + q' x  s.t.  l <= A x <= u``, P diagonal here.
Not re-entrant: each cached problem is guarded by a lock.
"""

from __future__ import annotations

import threading
import time
import warnings
from collections import OrderedDict
from collections.abc import Hashable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

#: OSQP settings for the force QPs: tight tolerances so that ||G f + w|| <= 1e-6 N.
OSQP_SETTINGS: dict = dict(
    verbose=False,
    eps_abs=1e-9,
    eps_rel=1e-9,
    eps_prim_inf=1e-6,
    eps_dual_inf=1e-6,
    polishing=True,
    polish_refine_iter=5,
    max_iter=4000,
    warm_starting=True,
)
#: Further attempts when the tight solve stops early (max iterations / inaccurate):
#: looser ADMM termination, then polishing recovers the exact active-set solution;
#: the caller verifies residual and cone constraints in numpy either way.
OSQP_FALLBACKS: tuple[dict, ...] = (
    dict(max_iter=20000),  # cold start, same tolerances
    dict(eps_abs=1e-6, eps_rel=1e-6, max_iter=20000),  # looser, then polish
)
_CLEAN = ("solved", "primal infeasible")

_CACHE_SIZE = 64
_cache: OrderedDict[Hashable, "FixedPatternQP"] = OrderedDict()
_cache_lock = threading.Lock()


@dataclass(frozen=True)
class QPSolution:
    """What OSQP returned: x, status string, iterations, solve time (s, OSQP's own run time)."""

    x: np.ndarray
    status: str
    iterations: int
    solve_time_s: float
    setup: bool


class FixedPatternQP:
    """An OSQP problem whose P (diagonal) and A sparsity patterns never change.

    Args:
        mask: (m, n) boolean structural pattern of A (True = entry stored, even if 0).
    """

    def __init__(self, mask: np.ndarray) -> None:
        mask = np.asarray(mask, dtype=bool)
        self.m, self.n = mask.shape
        # CSC order: column-major list of the stored entries.
        cols, rows = np.nonzero(mask.T)
        self._rows = rows
        self._cols = cols
        self._indptr = np.concatenate(([0], np.cumsum(mask.sum(axis=0)))).astype(np.int64)
        self._solver = None  # osqp.OSQP, set up on the first solve
        self._Ax: np.ndarray | None = None
        self._Px: np.ndarray | None = None
        self.lock = threading.Lock()

    def solve(self, P_diag: np.ndarray, q: np.ndarray, A: np.ndarray, l: np.ndarray, u: np.ndarray) -> QPSolution:
        """Solve with these data (A dense, only its pattern entries are used)."""
        Ax = A[self._rows, self._cols]
        Px = np.asarray(P_diag, dtype=float)
        with self.lock:
            setup = self._solver is None
            if setup:
                P = sp.csc_matrix((Px, np.arange(self.n), np.arange(self.n + 1)), shape=(self.n, self.n))
                Am = sp.csc_matrix((Ax, self._rows, self._indptr), shape=(self.m, self.n))
                import osqp  # here: OSQP is the fallback path, and its import (jinja2 for codegen) costs ~3 MB per node

                s = osqp.OSQP()
                s.setup(P, q, Am, l, u, **OSQP_SETTINGS)
                self._solver = s
            else:
                s = self._solver
                kw = {}
                new_A = not np.array_equal(Ax, self._Ax)
                if new_A:
                    kw["Ax"] = Ax
                if not np.array_equal(Px, self._Px):
                    kw["Px"] = Px
                s.update(q=q, l=l, u=u, **kw)
                if new_A:
                    # a different contact set: the previous solution is a bad warm start
                    s.warm_start(x=np.zeros(self.n), y=np.zeros(self.m))
            self._Ax, self._Px = Ax, Px
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = s.solve(raise_error=False)
                iters = int(res.info.iter)
                for fallback in OSQP_FALLBACKS:
                    if str(res.info.status) in _CLEAN:
                        break
                    s.update_settings(**fallback)
                    s.warm_start(x=np.zeros(self.n), y=np.zeros(self.m))
                    res = s.solve(raise_error=False)
                    iters += int(res.info.iter)
                    s.update_settings(eps_abs=OSQP_SETTINGS["eps_abs"], eps_rel=OSQP_SETTINGS["eps_rel"],
                                      max_iter=OSQP_SETTINGS["max_iter"])
            dt = time.perf_counter() - t0
            x = np.array(res.x, dtype=float, copy=True)
            return QPSolution(x=x, status=str(res.info.status), iterations=iters, solve_time_s=dt, setup=setup)


def cached_qp(key: Hashable, mask_factory) -> FixedPatternQP:
    """The cached :class:`FixedPatternQP` for ``key``; ``mask_factory()`` builds its pattern once."""
    with _cache_lock:
        qp = _cache.get(key)
        if qp is not None:
            _cache.move_to_end(key)
            return qp
        qp = FixedPatternQP(mask_factory())
        _cache[key] = qp
        while len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)
        return qp


def clear_cache() -> None:
    """Drop every cached solver (tests and benchmarks use it to time cold set-ups)."""
    with _cache_lock:
        _cache.clear()


def block_diag_mask(k: int, rows: int, d: int) -> np.ndarray:
    """(k rows, k d) pattern of a block diagonal of k dense (rows x d) blocks."""
    return np.kron(np.eye(k, dtype=bool), np.ones((rows, d), dtype=bool))


def block_diag_dense(block: np.ndarray, k: int) -> np.ndarray:
    """Dense block diagonal with k copies of ``block``."""
    return np.kron(np.eye(k), block)
