"""The OSQP fallback of the force QPs, set up afresh on every solve.

Problem form (OSQP): ``min 1/2 x' P x + q' x  s.t.  l <= A x <= u``, P diagonal here.

Until issue 19 the OSQP problems were cached per problem shape and only ``update``-d:
OSQP then warm-started from the previous grasp's solution and kept the step size rho it
had adapted there, so the same grasp evaluated twice in one process could end
``maximum iterations reached`` the first time and ``primal infeasible`` the second.
A fresh set-up (~250 us, DESIGN.md "The platform") costs little here: OSQP is only
reached when the exact NNLS answer fails verification, and every call now starts from
the same state, so the same data give the same answer in any order and any process.
(The module keeps its name for the imports; it caches nothing any more.)
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

#: OSQP settings for the force QPs: tight tolerances so that ||G f + w|| <= 1e-6 N.
#: No warm start (each solve is set up afresh anyway), and rho adapted every 25 iterations
#: (OSQP's default interval 0 times the rho updates by the set-up time, i.e. by the
#: machine's speed and load; a fixed interval makes them depend on the data only).
OSQP_SETTINGS: dict = dict(
    verbose=False,
    eps_abs=1e-9,
    eps_rel=1e-9,
    eps_prim_inf=1e-6,
    eps_dual_inf=1e-6,
    polishing=True,
    polish_refine_iter=5,
    max_iter=4000,
    warm_starting=False,
    adaptive_rho_interval=25,
)
#: One further attempt when the tight solve stops early (max iterations / inaccurate):
#: looser ADMM termination, then polishing recovers the exact active-set solution; the
#: caller verifies residual and cone constraints in numpy either way, and hands anything
#: unverified to Clarabel (``conic``).
OSQP_FALLBACK: dict = dict(eps_abs=1e-6, eps_rel=1e-6, max_iter=20000)
_CLEAN = ("solved", "primal infeasible")


@dataclass(frozen=True)
class QPSolution:
    """What OSQP returned: x, status string, iterations, solve time (s, wall)."""

    x: np.ndarray
    status: str
    iterations: int
    solve_time_s: float


def _solve_once(P, q, A, l, u, settings: dict):
    import osqp  # here: OSQP is the fallback path, and its import (jinja2 for codegen) costs ~3 MB per node

    s = osqp.OSQP()
    s.setup(P, q, A, l, u, **settings)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return s.solve(raise_error=False)


def solve_osqp(P_diag: np.ndarray, q: np.ndarray, A: sp.spmatrix, l: np.ndarray, u: np.ndarray) -> QPSolution:
    """Solve the QP with a freshly set-up OSQP (tight settings, then the looser fallback).

    Args:
        P_diag: (n,) diagonal of P; q: (n,) linear cost.
        A: (m, n) constraint matrix (sparse); l, u: (m,) bounds (+-inf allowed).
    """
    t0 = time.perf_counter()
    n = int(A.shape[1])
    P = sp.csc_matrix((np.asarray(P_diag, dtype=float), np.arange(n), np.arange(n + 1)), shape=(n, n))
    Am = sp.csc_matrix(A)
    res = _solve_once(P, q, Am, l, u, OSQP_SETTINGS)
    iters = int(res.info.iter)
    if str(res.info.status) not in _CLEAN:
        res = _solve_once(P, q, Am, l, u, {**OSQP_SETTINGS, **OSQP_FALLBACK})
        iters += int(res.info.iter)
    x = np.array(res.x, dtype=float, copy=True)
    return QPSolution(x=x, status=str(res.info.status), iterations=iters, solve_time_s=time.perf_counter() - t0)
