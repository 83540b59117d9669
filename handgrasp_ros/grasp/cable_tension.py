"""Cable tensions that balance the contact forces (body power, virtual work).

Each finger i is one coupled degree of freedom (fold s) pulled by its own cable.
For contact c on finger i the caller gives ``j_s_c`` (3,): the palm-frame velocity
of the contact point per unit fold (m per unit fold, ``J_c dtheta/ds``), and per
finger ``dx_ds_i`` (> 0): cable excursion per unit fold (m). The force ``f_c`` the
finger applies to the object loads the fold by virtual work (DESIGN.md, "The cable")

    tau_s,i = sum_{c on i} (j_s_c . f_c + (w_s_c . n_c) m_n,c)   (N m per unit fold)
    T_i     = tau_s,i / dx_ds_i                                (N), and a cable only pulls: T_i >= 0.

Palm contacts (finger ``palm``) carry no cable. ``w_s_c`` (3,) is the angular velocity
of the touching link per unit fold (rad per unit fold, ``J_omega dtheta/ds``, palm
frame) and ``m_n,c`` the soft-finger torsional moment the contact applies to the object
about its normal n_c: its virtual work on the fold is ``(dtheta/ds)' J_omega' n m_n``
(zero for the hard-finger and frictionless models, which carry no m_n; without
``w_s`` the torsion term is left out, as before issue 13).

Least-tension forces (a second QP, same constraint rows as equilibrium):

    min_f  sum_i T_i(f) + (delta / 2) ||f||^2
    s.t.   G f = -w_ext,  A_c f_c <= 0,  T_i(f) >= 0

The objective is linear; the tiny regulariser ``delta = 1e-6 ||c|| / max(|F_ext|, 1 N)``
(c the objective gradient, F_ext the external force) makes the QP strictly convex with
a unique solution and changes the total tension by a relative ~1e-6 at most.
Solved exactly like the min-norm problem (``ldp.py``: equality elimination + LDP by
NNLS), verified in numpy, with a fresh OSQP problem as the fallback and Clarabel
deciding when neither gives a verified answer (``equilibrium``); given the exact Coulomb
cone (``friction_cone.ExactCone``), the same problem is solved on it (SOCP, ``conic``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.grasp.conic import solve_conic
from handgrasp_ros.grasp.contact_model import ContactModel
from handgrasp_ros.grasp.equilibrium import EquilibriumResult, cone_rows, constraint_rows, forces_from_local
from handgrasp_ros.grasp.friction_cone import ExactCone, PyramidCone
from handgrasp_ros.grasp.ldp import polish, solve_qp
from handgrasp_ros.grasp.qp_cache import solve_osqp

#: Finger name of contacts that carry no cable.
PALM = "palm"
#: Relative weight of the strict-convexity regulariser in the least-tension QP.
REGULARISATION_REL: float = 1e-6


@dataclass(frozen=True)
class TensionResult:
    """Least-total-tension contact forces and the cable tensions they need.

    Attributes:
        fingers: fingers with a cable, in order of first contact.
        tensions_N: per-finger cable tension T_i of the least-tension solution, N.
        total_N: sum of ``tensions_N``, N (what the wearer must pull).
        min_norm_tensions_N: per-finger tensions of the min-norm forces (Hwang 2025's choice), N.
        min_norm_total_N: their sum, N.
        limit_N: fatigue-free limit = fatigue_free_fraction x wearer_max_cable_force_N.
        ratio: total_N / limit_N (> 1: over the limit).
        within_limit: ``feasible and total_N <= limit_N``.
        feasible: the least-tension QP solved (forces hold the object with T_i >= 0).
        wearer_max_cable_force_N, fatigue_free_fraction: the wearer parameters.
        regularisation: the delta used (1/N).
        equilibrium: the least-tension forces as an :class:`EquilibriumResult`.
    """

    fingers: tuple[str, ...]
    tensions_N: dict[str, float]
    total_N: float
    min_norm_tensions_N: dict[str, float]
    min_norm_total_N: float
    limit_N: float
    ratio: float
    within_limit: bool
    feasible: bool
    wearer_max_cable_force_N: float
    fatigue_free_fraction: float
    regularisation: float
    equilibrium: EquilibriumResult


def _check_inputs(j_s, finger_of_contact: Sequence[str], dx_ds: Mapping[str, float]):
    J = np.asarray(j_s, dtype=float)
    k = len(finger_of_contact)
    if J.shape != (k, 3) or not np.isfinite(J).all():
        raise GraspInputError(f"j_s must be a finite ({k}, 3) array (m per unit fold), got shape {J.shape}")
    fingers = tuple(dict.fromkeys(f for f in finger_of_contact if f != PALM))
    for fi in fingers:
        if fi not in dx_ds:
            raise GraspInputError(f"dx_ds has no cable excursion rate for finger {fi!r}")
        v = float(dx_ds[fi])
        if not math.isfinite(v) or v <= 0:
            raise GraspInputError(f"dx_ds[{fi!r}] must be finite and > 0 m per unit fold, got {v}")
    return J, fingers


def tension_rows(bases: np.ndarray, d: int, J: np.ndarray, finger_of_contact: Sequence[str],
                 fingers: tuple[str, ...], dx_ds: Mapping[str, float],
                 omega_s: np.ndarray | None = None) -> np.ndarray:
    """R (n_fingers, d k) with ``T = R f`` for stacked local forces f.

    ``omega_s`` (k, 3): link angular velocity per unit fold (rad, palm frame); with the
    soft-finger model (d = 4) it puts ``(w_s . n) / dx_ds`` on the torsion component m_n.
    """
    k = bases.shape[0]
    R = np.zeros((len(fingers), k, d))
    idx = {fi: i for i, fi in enumerate(fingers)}
    # j_s . (B f_local) = (B^T j_s) . f_local on the (n, t1, t2) components.
    dd = min(d, 3)
    local = (J[:, :, None] * bases[:, :, :dd]).sum(axis=1)  # (k, dd)
    rows, cols, scale = [], [], []  # (finger row, contact, dx_ds) per cable contact
    for c, fi in enumerate(finger_of_contact):
        if fi != PALM:
            rows.append(idx[fi])
            cols.append(c)
            scale.append(float(dx_ds[fi]))
    if rows:
        R[rows, cols, :dd] = local[cols, :dd] / np.array(scale)[:, None]
        if d == 4 and omega_s is not None:
            Wn = np.einsum("ki,ki->k", np.asarray(omega_s, dtype=float), bases[:, :, 0])  # w_s . n
            R[rows, cols, 3] = Wn[cols] / np.array(scale)
    return R.reshape(len(fingers), k * d)


def min_tension_forces(
    G: np.ndarray,
    bases: np.ndarray,
    model: ContactModel,
    cone: PyramidCone | ExactCone,
    w_ext: np.ndarray,
    j_s: np.ndarray,
    finger_of_contact: Sequence[str],
    dx_ds: Mapping[str, float],
    *,
    min_norm: EquilibriumResult | None = None,
    wearer_max_cable_force_N: float,
    fatigue_free_fraction: float,
    omega_s: np.ndarray | None = None,
) -> TensionResult:
    """Least-total-tension forces holding the object, and the tensions (see module doc).

    Args:
        G, bases, model, cone: as for :func:`~handgrasp_ros.grasp.equilibrium.min_norm_forces` (the
            exact cone: the SOCP by Clarabel).
        w_ext: (6,) external wrench, palm frame, about the reference.
        j_s: (k, 3) contact velocity per unit fold, palm frame, m.
        finger_of_contact: finger per contact; ``palm`` contacts carry no cable.
        dx_ds: cable excursion per unit fold per finger, m (> 0).
        min_norm: the min-norm solution, to report its tensions too.
        wearer_max_cable_force_N: the wearer's maximum cable force, N.
        fatigue_free_fraction: fraction of it sustainable without fatigue (0, 1].
        omega_s: (k, 3) angular velocity of each contact's link per unit fold, rad, palm
            frame: the soft-finger torsion's share of the fold balance (module doc).
    """
    if not (np.isfinite(wearer_max_cable_force_N) and wearer_max_cable_force_N > 0):
        raise GraspInputError(f"wearer_max_cable_force_N must be > 0 N, got {wearer_max_cable_force_N}")
    if not (np.isfinite(fatigue_free_fraction) and 0 < fatigue_free_fraction <= 1):
        raise GraspInputError(f"fatigue_free_fraction must be in (0, 1], got {fatigue_free_fraction}")
    J, fingers = _check_inputs(j_s, finger_of_contact, dx_ds)
    k = bases.shape[0]
    d = model.dim
    if omega_s is not None:
        omega_s = np.asarray(omega_s, dtype=float)
        if omega_s.shape != (k, 3) or not np.isfinite(omega_s).all():
            raise GraspInputError(f"omega_s must be a finite ({k}, 3) array (rad per unit fold), got {omega_s.shape}")
    w = np.asarray(w_ext, dtype=float).reshape(6)
    R = tension_rows(bases, d, J, finger_of_contact, fingers, dx_ds, omega_s)
    nf = len(fingers)
    c = R.sum(axis=0)
    w3 = w[:3]
    delta = REGULARISATION_REL * max(math.sqrt(float(c @ c)), 1e-12) / max(math.sqrt(float(w3 @ w3)), 1.0)

    def pushes(e: EquilibriumResult) -> bool:
        Tx = R @ e.f
        return bool(nf and Tx.min() < -1e-9 * max(1.0, float(np.abs(Tx).max())))

    if isinstance(cone, ExactCone):
        sol = solve_conic(G, w, cone, R=R, c=c, delta=delta)
        eq = forces_from_local(sol.x, bases, d, w, G, sol.status, sol.iterations, sol.solve_time_s, True, cone,
                               solver="clarabel")
        if eq.feasible and pushes(eq):  # T >= -1e-7 relative is Clarabel's accuracy
            Tx = R @ eq.f
            if Tx.min() < -1e-7 * max(1.0, float(np.abs(Tx).max())):
                eq = forces_from_local(eq.f, bases, d, w, G, f"solved, but a cable pushes (T = {Tx.min():.3g} N)",
                                       eq.iterations, eq.solve_time_s, False, cone, solver="clarabel")
        return _result(eq, R, fingers, min_norm, wearer_max_cable_force_N, fatigue_free_fraction, delta)

    Hc = cone_rows(cone, k)
    H = sp.vstack((Hc, sp.csr_matrix(-R)), format="csr")
    ex = solve_qp(G, -w, H, c, delta)
    eq = None

    def verified(x, solver="nnls", status="solved", iters=ex.active, t=ex.solve_time_s):
        e = forces_from_local(x, bases, d, w, G, status, iters, t, True, cone, solver=solver)
        if not e.feasible or pushes(e):
            return None
        return e

    if ex.status == "primal infeasible":
        eq = forces_from_local(np.full(k * d, np.nan), bases, d, w, G, "primal infeasible", ex.active,
                               ex.solve_time_s, True, cone)
    elif ex.status == "solved":
        eq = verified(ex.x)
        if eq is None:  # round-off amplified by 1/delta: project onto the active rows
            xp = polish(G, -w, H, ex)
            eq = verified(xp)
            if eq is None:  # and onto the rows it pushed just past 0 (weakly active)
                eq = verified(polish(G, -w, H, ex, np.flatnonzero(H @ xp > 0.0)))
    if eq is None:
        sol = _osqp_tension(G, cone, k, d, w, R, c, delta)
        if sol.status == "solved":
            eq = verified(sol.x, "osqp", sol.status, sol.iterations, sol.solve_time_s)
    if eq is None:  # NNLS and OSQP gave no verified answer: the interior-point method decides
        sol = solve_conic(G, w, cone, R=R, c=c, delta=delta)
        eq = forces_from_local(sol.x, bases, d, w, G, sol.status, sol.iterations, sol.solve_time_s, True, cone,
                               solver="clarabel")
        if eq.feasible and pushes(eq):
            Tx = R @ eq.f
            if Tx.min() < -1e-7 * max(1.0, float(np.abs(Tx).max())):
                eq = forces_from_local(eq.f, bases, d, w, G, f"solved, but a cable pushes (T = {Tx.min():.3g} N)",
                                       eq.iterations, eq.solve_time_s, False, cone, solver="clarabel")
    return _result(eq, R, fingers, min_norm, wearer_max_cable_force_N, fatigue_free_fraction, delta)


def _result(eq: EquilibriumResult, R: np.ndarray, fingers: tuple[str, ...], min_norm: EquilibriumResult | None,
            wearer_max_cable_force_N: float, fatigue_free_fraction: float, delta: float) -> TensionResult:
    nf = len(fingers)
    T = R @ eq.f if eq.feasible else np.full(nf, np.nan)
    T = np.maximum(T, 0.0) if eq.feasible else T
    tensions = {fi: float(T[i]) for i, fi in enumerate(fingers)}
    total = float(T.sum()) if eq.feasible else float("nan")
    if min_norm is not None and min_norm.feasible:
        Tm = R @ min_norm.f
        mn = {fi: float(Tm[i]) for i, fi in enumerate(fingers)}
        mn_total = float(Tm.sum())
    else:
        mn = {fi: float("nan") for fi in fingers}
        mn_total = float("nan")
    limit = fatigue_free_fraction * wearer_max_cable_force_N
    return TensionResult(
        fingers=fingers, tensions_N=tensions, total_N=total, min_norm_tensions_N=mn, min_norm_total_N=mn_total,
        limit_N=limit, ratio=total / limit, within_limit=bool(eq.feasible and total <= limit),
        feasible=eq.feasible, wearer_max_cable_force_N=float(wearer_max_cable_force_N),
        fatigue_free_fraction=float(fatigue_free_fraction), regularisation=delta, equilibrium=eq,
    )


def _osqp_tension(G, cone, k, d, w, R, c, delta):
    """The OSQP least-tension problem (fallback when the exact answer fails verification)."""
    A0 = constraint_rows(G, cone, k)
    A = sp.vstack((A0, sp.csr_matrix(R)), format="csc")
    n_cone = A0.shape[0] - 6
    nf = R.shape[0]
    l = np.concatenate((-w, np.full(n_cone, -np.inf), np.zeros(nf)))
    u = np.concatenate((-w, np.zeros(n_cone), np.full(nf, np.inf)))
    # Scaled objective: (1/delta) c'f + 1/2 ||f||^2 has the same minimiser, P = I.
    return solve_osqp(np.ones(k * d), c / delta, A, l, u)

