"""Smallest contact forces that hold the object (Hwang 2025's equilibrium QP).

    min_f ||f||^2   s.t.   G f = -w_ext,   A_i f_i <= 0  (linearised cone, incl. f_n >= 0)

(the minimum-norm static equilibrium, e.g. Prattichizzo & Trinkle, Springer
Handbook of Robotics, ch. 28, eq. 28.12 with a quadratic cost). ``f`` is in local
contact coordinates (d per contact); with B orthonormal, ||f|| is the palm-frame
force norm (soft finger: plus the torsional moments, N m, weighted 1 N per N m).

``w_ext`` is the external wrench on the object, [force; torque about the reference],
palm frame: gravity (:func:`gravity_wrench`) plus an optional extra 6-vector.
Solved exactly (equality elimination + least-distance programming by NNLS, see
``ldp.py``): finite, no ADMM tolerances, ~50-150 us for 5 contacts. The answer is
verified in numpy (residual <= RESIDUAL_TOL_N, cone rows); should that check fail,
OSQP is solved as a fallback (set up afresh: no warm start from an earlier grasp, see
qp_cache), and should OSQP not give a verified solution either, Clarabel's
interior-point method decides (``conic.solve_conic`` on the pyramid rows). Each of
the three is stateless, so a grasp's answer never depends on what was solved before it
(issue 19). ``EquilibriumResult.solver`` says which one decided. An infeasible grasp is
a result (``feasible=False``, status ``primal infeasible``), never an exception.

Given the exact Coulomb cone (``friction_cone.ExactCone``) instead of the pyramid,
:func:`min_norm_forces` solves the same problem on it (an SOCP by Clarabel, ``conic``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.grasp.conic import solve_conic
from handgrasp_ros.grasp.contact_model import ContactModel
from handgrasp_ros.grasp.friction_cone import ExactCone, PyramidCone
from handgrasp_ros.grasp.ldp import solve_qp
from handgrasp_ros.grasp.qp_cache import solve_osqp

#: Standard gravity, m/s^2.
STANDARD_GRAVITY: float = 9.80665
#: Largest equilibrium residual ||G f + w_ext|| (N, N m mixed) accepted as "solved".
RESIDUAL_TOL_N: float = 1e-6


def gravity_wrench(
    mass: float,
    direction,
    g: float = STANDARD_GRAVITY,
    com_offset=None,
) -> np.ndarray:
    """Gravity wrench on the object, ``w_g = [m g d; r_com x m g d]`` (palm frame).

    Args:
        mass: object mass, kg (finite, >= 0).
        direction: gravity direction d in the palm frame (normalised here; the hand
            can be held in any orientation).
        g: gravitational acceleration, m/s^2.
        com_offset: centre of mass minus the torque reference, palm frame, m
            (default zero: the reference is the centroid = centre of mass).

    Returns:
        (6,) [force N; torque N m about the reference].
    """
    if not np.isfinite(mass) or mass < 0:
        raise GraspInputError(f"object mass must be finite and >= 0 kg, got {mass}")
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.shape != (3,) or not np.isfinite(d).all() or (dn := math.sqrt(float(d @ d))) < 1e-12:
        raise GraspInputError(f"gravity direction must be a finite non-zero 3-vector, got {direction!r}")
    F = mass * g * d / dn
    out = np.zeros(6)
    out[:3] = F
    if com_offset is not None:
        r = np.asarray(com_offset, dtype=float).reshape(3)
        out[3:] = (r[1] * F[2] - r[2] * F[1], r[2] * F[0] - r[0] * F[2], r[0] * F[1] - r[1] * F[0])
    return out


@dataclass(frozen=True)
class EquilibriumResult:
    """Contact forces holding the object (min-norm, or min-tension in cable_tension).

    Attributes:
        feasible: a solver solved it and the answer passed verification (``residual_N <= 1e-6``, cone rows).
        status: the deciding solver's status (``solved``, ``primal infeasible``, ...), with a
            note appended when the residual check fails.
        iterations: OSQP ADMM / Clarabel interior-point iterations; for the exact (NNLS)
            path the number of active inequality constraints at the solution.
        solve_time_s: wall time of the solve, s.
        residual_N: ``||G f + w_ext||`` (force N and torque N m stacked).
        f: (d k,) stacked local forces.
        f_local: (k, d) local coordinates ``(f_n, f_t1, f_t2[, m_n])`` per contact.
        forces: (k, 3) palm-frame force applied TO the object by each contact, N.
        normal_forces: (k,) ``f_n``, N (>= 0).
        tangential_forces: (k, 3) palm-frame tangential (friction) part, N.
        torsion_moments: (k,) soft-finger moment about n, N m (0 otherwise).
        w_ext: (6,) external wrench balanced.
        solver: which solver decided: ``nnls`` (the exact active-set path), ``osqp`` (its
            fallback) or ``clarabel`` (the last resort, and every exact-cone problem).
        cone: the friction cone solved on: ``pyramid`` (linearised) or ``exact`` (Coulomb).
    """

    feasible: bool
    status: str
    iterations: int
    solve_time_s: float
    residual_N: float
    f: np.ndarray
    f_local: np.ndarray
    forces: np.ndarray
    normal_forces: np.ndarray
    tangential_forces: np.ndarray
    torsion_moments: np.ndarray
    w_ext: np.ndarray
    solver: str = "nnls"
    cone: str = "pyramid"

    @property
    def infeasible(self) -> bool:
        """True when a solver proved (certificate) that no admissible forces exist."""
        return self.status.startswith("primal infeasible")


_H_CACHE: dict = {}


def cone_rows(cone: PyramidCone, k: int) -> sp.csr_matrix:
    """``blockdiag(A_cone)`` (k rows_cone, k d) as a sparse matrix built block by block
    (memory linear in k: no dense Kronecker product), cached per (cone, k); read-only."""
    key = (cone.A.tobytes(), cone.A.shape, k)
    H = _H_CACHE.get(key)
    if H is None:
        if len(_H_CACHE) > 256:
            _H_CACHE.clear()
        H = block_diag_sparse(np.asarray(cone.A, dtype=float), k)
        _H_CACHE[key] = H
    return H


def block_diag_sparse(block: np.ndarray, k: int) -> sp.csr_matrix:
    """k copies of ``block`` (rows, d) on the diagonal, CSR (explicit zeros of the block kept)."""
    rows, d = block.shape
    r = (np.arange(k)[:, None, None] * rows + np.arange(rows)[None, :, None]) + np.zeros((1, 1, d), dtype=int)
    c = (np.arange(k)[:, None, None] * d + np.arange(d)[None, None, :]) + np.zeros((1, rows, 1), dtype=int)
    v = np.broadcast_to(block, (k, rows, d))
    return sp.csr_matrix((v.ravel(), (r.ravel(), c.ravel())), shape=(k * rows, k * d))


def constraint_rows(G: np.ndarray, cone: PyramidCone, k: int) -> sp.csc_matrix:
    """Constraint matrix ``[G; blockdiag(A_cone)]`` of the OSQP problems, sparse (CSC)."""
    return sp.vstack((sp.csr_matrix(G), cone_rows(cone, k)), format="csc")


def forces_from_local(f: np.ndarray, bases: np.ndarray, d: int, w_ext: np.ndarray, G: np.ndarray, status: str,
                      iterations: int, solve_time_s: float, ok: bool, cone: PyramidCone | ExactCone, *,
                      solver: str = "nnls") -> EquilibriumResult:
    """Package a stacked local force vector into an :class:`EquilibriumResult`.

    A solved answer is verified: the residual, and the rows of ``cone`` (the cone it was
    solved on, whose name the result carries), to ``cone.tol_rel`` of the largest force component.
    """
    k = bases.shape[0]
    fl = f.reshape(k, d)
    if np.isfinite(f).all():
        res = G @ f + w_ext
        residual = math.sqrt(float(res @ res))
    else:
        residual = float("inf")
    feasible = ok and status == "solved" and residual <= RESIDUAL_TOL_N
    if ok and status == "solved" and not feasible:
        status = f"solved, but residual {residual:.3g} exceeds {RESIDUAL_TOL_N:g}"
    if feasible:
        viol = cone.violation(fl)
        if viol > cone.tol_rel * max(float(np.abs(fl).max()), 1e-12):
            feasible = False
            status = f"solved, but {cone.violated} {viol:.3g}"
    fn = fl[:, 0].copy()
    normal = bases[:, :, 0] * fn[:, None]
    if d >= 3:
        tangential = bases[:, :, 1] * fl[:, 1, None] + bases[:, :, 2] * fl[:, 2, None]
    else:
        tangential = np.zeros((k, 3))
    torsion = fl[:, 3].copy() if d == 4 else np.zeros(k)
    return EquilibriumResult(
        feasible=feasible, status=status, iterations=iterations, solve_time_s=solve_time_s,
        residual_N=residual, f=f, f_local=fl, forces=normal + tangential, normal_forces=fn,
        tangential_forces=tangential, torsion_moments=torsion, w_ext=w_ext, solver=solver, cone=cone.name,
    )


def min_norm_forces(
    G: np.ndarray,
    bases: np.ndarray,
    model: ContactModel,
    cone: PyramidCone | ExactCone,
    w_ext: np.ndarray,
) -> EquilibriumResult:
    """Solve ``min ||f||^2 s.t. G f = -w_ext, f_i in cone``.

    On the pyramid (``A_i f_i <= 0``): NNLS, then OSQP, then Clarabel; on the exact cone: the
    SOCP by Clarabel.

    Args:
        G: (6, d k) grasp map.
        bases: (k, 3, 3) contact bases (palm frame), to express forces in the palm frame.
        model: the contact model (gives d).
        cone: its friction cone (same for every contact): ``model.cone(mu, m)`` or ``model.exact_cone(mu)``.
        w_ext: (6,) external wrench on the object, palm frame, about the reference.
    """
    k = bases.shape[0]
    d = model.dim
    w = np.asarray(w_ext, dtype=float).reshape(6)
    if isinstance(cone, ExactCone):
        sol = solve_conic(G, w, cone)
        return forces_from_local(sol.x, bases, d, w, G, sol.status, sol.iterations, sol.solve_time_s, True, cone,
                                 solver="clarabel")
    ex = solve_qp(G, -w, cone_rows(cone, k))
    if ex.status == "primal infeasible":
        return forces_from_local(np.full(k * d, np.nan), bases, d, w, G, "primal infeasible", ex.active,
                                 ex.solve_time_s, True, cone)
    if ex.status == "solved":
        res = forces_from_local(ex.x, bases, d, w, G, "solved", ex.active, ex.solve_time_s, True, cone)
        if res.feasible:
            return res
    res = _osqp_min_norm(G, bases, model, cone, w)
    if res.feasible:
        return res
    # NNLS and OSQP gave no verified answer (or disagree): the interior-point method decides
    sol = solve_conic(G, w, cone)
    return forces_from_local(sol.x, bases, d, w, G, sol.status, sol.iterations, sol.solve_time_s, True, cone,
                             solver="clarabel")


def _osqp_min_norm(G, bases, model, cone, w) -> EquilibriumResult:
    """The OSQP path (fallback when the exact answer fails verification)."""
    k = bases.shape[0]
    d = model.dim
    A = constraint_rows(G, cone, k)
    n_cone = A.shape[0] - 6
    l = np.concatenate((-w, np.full(n_cone, -np.inf)))
    u = np.concatenate((-w, np.zeros(n_cone)))
    sol = solve_osqp(np.ones(k * d), np.zeros(k * d), A, l, u)
    return forces_from_local(sol.x, bases, d, w, G, sol.status, sol.iterations, sol.solve_time_s, True, cone,
                             solver="osqp")
