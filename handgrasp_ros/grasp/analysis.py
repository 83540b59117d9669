"""One call that analyses a grasp: forces, cables, force closure, quality, verdict.

Frames and units: every geometric quantity is in the palm frame, SI (m, kg, N, N m).
Wrenches are [force; torque about the object centroid] applied TO the object.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.grasp.cable_tension import TensionResult, min_tension_forces
from handgrasp_ros.grasp.contact_model import get_model
from handgrasp_ros.grasp.equilibrium import EquilibriumResult, gravity_wrench, min_norm_forces
from handgrasp_ros.grasp.finger_wrenches import finger_loads
from handgrasp_ros.grasp.force_closure import force_closure_rank, primitive_wrenches
from handgrasp_ros.grasp.grasp_map import grasp_map_and_bases
from handgrasp_ros.grasp.produced import HoldingVerdict
from handgrasp_ros.grasp.quality import ferrari_canny_epsilon, sigma_min, wrench_hull_volume
from handgrasp_ros.grasp.verdict import CANNOT_HOLD_N, ReasonCode, decide
from handgrasp_ros.grasp.verdict import level as verdict_level
from handgrasp_ros.settings import DEFAULTS, GraspSettings

#: Tolerance on |n| - 1 for contact normals (they are re-normalised within it).
NORMAL_TOL: float = 1e-3

Answer = TypeVar("Answer", EquilibriumResult, TensionResult)


@dataclass(frozen=True)
class ContactForce:
    """The force one contact applies to the object (palm frame).

    Attributes: finger, link; force_N (3,) total; normal_N (scalar f_n >= 0);
    tangential_N (3,) friction part; torsion_Nm (soft finger moment about n).
    """

    finger: str
    link: str
    force_N: np.ndarray
    normal_N: float
    tangential_N: np.ndarray
    torsion_Nm: float


@dataclass(frozen=True)
class GraspResult:
    """Everything :func:`analyse_grasp` found.

    Attributes:
        contacts: the contacts analysed.
        forces: min-norm force per contact (:class:`ContactForce`), empty without contacts.
        equilibrium: min-norm :class:`EquilibriumResult` (None without contacts).
        tension: least-tension :class:`TensionResult` (None unless j_s/dx_ds given
            and equilibrium is feasible).
        force_closure: force-closure test result; force_closure_margin its LP margin in [0, 1].
        epsilon: Ferrari-Canny L1 epsilon (scaled wrenches, N); None when not computed.
        volume: hull volume (scaled wrench space); None when not computed.
        sigma_min: smallest singular value of the torque-scaled G.
        torque_scale_m: L used to scale torques, ``[f; tau / L]``, m.
        holds, reason, reason_code: the verdict (see verdict.py).
        w_ext: (6,) external wrench balanced (gravity + extra), N / N m.
        model, mu, cone_facets: the contact model used.
        cone: the cone asked for (``pyramid``: linearised, every "cannot hold" / "over the
            limit" confirmed on the exact cone; ``exact``: the exact Coulomb cone throughout).
        cone_decided: the cone whose solution decided the verdict (``pyramid`` or ``exact``).
        solver: the solver whose answer decided the verdict (``nnls``, ``osqp``, ``clarabel``;
            ``none`` without contacts).
        pyramid_reason_code: with ``cone="pyramid"``, the reason code the pyramid alone gave
            (differs from ``reason_code`` where the exact cone overturned it); None with ``exact``.
        stability: what "holds" means for the verdict: ``weak`` (some cone forces balance the load,
            every finger's tension free: :func:`analyse_grasp`'s own) or ``produced`` (the forces the
            hand produces at the wearer's pull, :func:`handgrasp_ros.holding.judged_by_produced_forces`).
        holding: with ``produced``, that verdict whole (least pull, pull range, the wearer's pull,
            the forces); None with ``weak``.
        weak_reason_code: with ``produced``, what the weak verdict said; None with ``weak``.
        timings_s: wall time per stage, s (keys: inputs, grasp_map, equilibrium,
            tension, force_closure, quality, total; exact_confirmation: the part of
            equilibrium + tension spent confirming a pyramid answer on the exact cone).
    """

    contacts: tuple[Contact, ...]
    forces: tuple[ContactForce, ...]
    equilibrium: EquilibriumResult | None
    tension: TensionResult | None
    force_closure: bool
    force_closure_margin: float
    epsilon: float | None
    volume: float | None
    sigma_min: float
    torque_scale_m: float
    holds: bool
    reason: str
    reason_code: ReasonCode
    w_ext: np.ndarray
    model: str
    mu: float
    cone_facets: int
    timings_s: dict[str, float] = field(default_factory=dict)
    cone: str = "pyramid"
    cone_decided: str = "pyramid"
    solver: str = "none"
    pyramid_reason_code: ReasonCode | None = None
    stability: str = "weak"
    holding: HoldingVerdict | None = None
    weak_reason_code: ReasonCode | None = None

    @property
    def level(self) -> str:
        """Diagnostic level (:func:`~handgrasp_ros.grasp.verdict.level`): ``OK`` (holds, force
        closure), ``WARN`` (holds only), ``ERROR``."""
        return verdict_level(self.holds, self.force_closure, self.reason_code)

    @property
    def required_cable_tension_N(self) -> float:
        """Least total cable tension of the forces that balance gravity, N, even over the
        wearer's limit; :data:`~handgrasp_ros.grasp.verdict.CANNOT_HOLD_N` (NaN) when no such
        forces exist or cables were not analysed. With ``stability: produced`` the wearer's pull
        the verdict tells (``holding.pull_N``, also over the limit), NaN where none holds."""
        if self.holding is not None:  # the wearer's pull the produced forces need, even over the limit
            p = self.holding.pull_N
            return CANNOT_HOLD_N if p is None else float(p)
        t = self.tension
        return float(t.total_N) if t is not None and t.feasible and math.isfinite(t.total_N) else CANNOT_HOLD_N

    @property
    def cable_tension_ratio(self) -> float:
        """``required_cable_tension_N`` over the wearer's fatigue-free limit (NaN without one):
        the least-tension total's, or with ``stability: produced`` the told pull's."""
        if self.holding is not None:
            p = self.holding.pull_N
            return math.nan if p is None or self.holding.limit_N <= 0 else float(p) / self.holding.limit_N
        t = self.tension
        return math.nan if t is None else float(t.ratio)

    @property
    def contact_forces_N(self) -> list[np.ndarray]:
        """Per contact (``contacts``' order) the (3,) force on the object, N, palm frame: the
        min-norm forces, or with ``stability: produced`` the forces the hand produces at the
        wearer's pull (the near links it settles onto are ``holding.contacts`` beyond these)."""
        hv = self.holding
        if hv is not None and hv.forces is not None:
            return [np.asarray(f, dtype=float) for f in hv.forces.forces[:len(self.contacts)]]
        return [np.asarray(cf.force_N, dtype=float) for cf in self.forces]

    @property
    def cable_tension_N(self) -> float:
        """Least total cable tension that holds the object, N (within the limit);
        :data:`~handgrasp_ros.grasp.verdict.CANNOT_HOLD_N` (NaN) when it cannot hold."""
        return self.required_cable_tension_N if self.holds else CANNOT_HOLD_N

    def to_dict(self) -> dict:
        """JSON-ready dict (plain floats, lists, str, bool, None; NaN stays NaN)."""
        def f(x):
            return None if x is None else float(x)

        eq = self.equilibrium
        d = {
            "holds": bool(self.holds),
            "reason": self.reason,
            "reason_code": self.reason_code.value,
            "level": self.level,
            "model": self.model,
            "mu": float(self.mu),
            "cone_facets": int(self.cone_facets),
            "cone": self.cone,
            "cone_decided": self.cone_decided,
            "solver": self.solver,
            "pyramid_reason_code": None if self.pyramid_reason_code is None else self.pyramid_reason_code.value,
            "num_contacts": len(self.contacts),
            "contacts": [
                {"point": [float(v) for v in c.point], "normal": [float(v) for v in c.normal],
                 "finger": c.finger, "link": c.link, "face": int(c.face), "depth": float(c.depth),
                 "part": int(c.part), "feature": c.feature}
                for c in self.contacts
            ],
            "forces": [
                {"finger": cf.finger, "link": cf.link, "force_N": [float(v) for v in cf.force_N],
                 "normal_N": float(cf.normal_N), "tangential_N": [float(v) for v in cf.tangential_N],
                 "tangential_magnitude_N": float(np.linalg.norm(cf.tangential_N)),
                 "torsion_Nm": float(cf.torsion_Nm)}
                for cf in self.forces
            ],
            "normal_forces_N": finger_loads(self)[0],
            "w_ext": [float(v) for v in self.w_ext],
            "equilibrium": None if eq is None else {
                "feasible": bool(eq.feasible), "status": eq.status, "iterations": int(eq.iterations),
                "solve_time_s": float(eq.solve_time_s), "residual_N": float(eq.residual_N),
                "solver": eq.solver, "cone": eq.cone,
            },
            "tension": None,
            "force_closure": bool(self.force_closure),
            "force_closure_margin": float(self.force_closure_margin),
            "epsilon": f(self.epsilon),
            "volume": f(self.volume),
            "sigma_min": float(self.sigma_min),
            "torque_scale_m": float(self.torque_scale_m),
            "timings_s": {k: float(v) for k, v in self.timings_s.items()},
            "stability": self.stability,
            "weak_reason_code": None if self.weak_reason_code is None else self.weak_reason_code.value,
            "cable_tension_N": f(self.cable_tension_N) if math.isfinite(self.cable_tension_N) else None,
            "required_cable_tension_N": (f(self.required_cable_tension_N)
                                         if math.isfinite(self.required_cable_tension_N) else None),
            "holding": None if self.holding is None else self.holding.to_dict(),
        }
        t = self.tension
        if t is not None:
            d["tension"] = {
                "fingers": list(t.fingers),
                "tensions_N": {k: float(v) for k, v in t.tensions_N.items()},
                "total_N": float(t.total_N),
                "min_norm_tensions_N": {k: float(v) for k, v in t.min_norm_tensions_N.items()},
                "min_norm_total_N": float(t.min_norm_total_N),
                "limit_N": float(t.limit_N), "ratio": float(t.ratio), "within_limit": bool(t.within_limit),
                "feasible": bool(t.feasible), "status": t.equilibrium.status,
                "solver": t.equilibrium.solver, "cone": t.equilibrium.cone,
                "wearer_max_cable_force_N": float(t.wearer_max_cable_force_N),
                "fatigue_free_fraction": float(t.fatigue_free_fraction),
                "solve_time_s": float(t.equilibrium.solve_time_s),
                "residual_N": float(t.equilibrium.residual_N),
                # the least-tension forces behind total_N (``forces`` above are the min-norm ones)
                "forces_N": [[float(v) for v in row] for row in np.asarray(t.equilibrium.forces).reshape(-1, 3)],
            }
        return d


def _vec3(x, what: str) -> np.ndarray:
    v = np.asarray(x, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise GraspInputError(f"{what} must be a finite 3-vector, got {x!r}")
    return v


def _contact_arrays(contacts: Sequence[Contact]) -> tuple[np.ndarray, np.ndarray]:
    """(P, N) of the contacts (N re-normalised); GraspInputError for malformed contacts.

    Fast path: one array build and one finiteness / unit-length check for well-formed
    input; anything unusual goes through :func:`_contact_arrays_checked` (same errors).
    """
    k = len(contacts)
    if all(type(c) is Contact for c in contacts):
        try:
            A = np.array([(c.point, c.normal) for c in contacts], dtype=float)
        except (ValueError, TypeError):
            A = None
        if A is not None and A.shape == (k, 2, 3) and np.isfinite(A).all():
            P = A[:, 0]
            N = A[:, 1]
            nn = np.sqrt((N * N).sum(axis=1))
            if (np.abs(nn - 1.0) <= NORMAL_TOL).all():
                return P, N / nn[:, None]
    return _contact_arrays_checked(contacts)


def _contact_arrays_checked(contacts: Sequence[Contact]) -> tuple[np.ndarray, np.ndarray]:
    k = len(contacts)
    for i, c in enumerate(contacts):
        if not isinstance(c, Contact):
            raise GraspInputError(f"contact {i} is a {type(c).__name__}, not a Contact")
    try:
        P = np.array([c.point for c in contacts], dtype=float).reshape(k, 3)
        N = np.array([c.normal for c in contacts], dtype=float).reshape(k, 3)
    except ValueError as e:
        raise GraspInputError(f"contact points and normals must be 3-vectors ({e})") from None
    bad = np.nonzero(~np.all(np.isfinite(P) & np.isfinite(N), axis=1))[0]
    if bad.size:
        i = int(bad[0])
        raise GraspInputError(f"contact {i} ({contacts[i].link}) has a non-finite point or normal")
    nn = np.sqrt(np.einsum("ki,ki->k", N, N))
    bad = np.nonzero(np.abs(nn - 1.0) > NORMAL_TOL)[0]
    if bad.size:
        i = int(bad[0])
        raise GraspInputError(f"contact {i} ({contacts[i].link}) normal has length {nn[i]:.6g}, not 1")
    return P, N / nn[:, None]


def confirm_on_exact(answer: Answer, settled: bool, proved_infeasible: Callable[[Answer], bool],
                     solve_exact: Callable[[], Answer]) -> tuple[Answer, Answer | None, float]:
    """A pyramid answer confirmed on the exact cone: ``(answer, the pyramid answer it replaced or
    None, seconds spent on the exact cone)``.

    The pyramid is inscribed in the exact cone (``friction_cone``), so a ``settled`` answer (holds,
    within the limit) stands. Any other is solved again on the exact cone (``solve_exact``), and the
    exact answer replaces it when it is an answer (feasible, or proved infeasible) or when the
    pyramid's own was no proof either (a solver failure); a pyramid proof of infeasibility stands
    against an exact-cone solver failure.
    """
    if settled:
        return answer, None, 0.0
    t0 = time.perf_counter()
    exact = solve_exact()
    dt = time.perf_counter() - t0
    if exact.feasible or proved_infeasible(exact) or not proved_infeasible(answer):
        return exact, answer, dt
    return answer, None, dt


def analyse_grasp(
    contacts: Sequence[Contact],
    centroid,
    mass: float,
    settings: GraspSettings | None = None,
    *,
    j_s=None,
    dx_ds: Mapping[str, float] | None = None,
    extra_wrench=None,
    characteristic_length: float | None = None,
    torsion_gamma_m: float | None = None,
    omega_s=None,
    **changes,
) -> GraspResult:
    """Analyse a grasp: min-norm forces, cable tensions, force closure, quality, verdict.

    Args:
        contacts: contacts (palm frame; inward normals).
        centroid: object centroid = centre of mass = torque reference, palm frame, m.
        mass: object mass, kg.
        j_s: (k, 3) per contact: contact-point velocity per unit fold, palm frame, m
            (rows of palm contacts are ignored). Enables the cable analysis.
        dx_ds: per finger: cable excursion per unit fold, m (> 0). Required with j_s.
        settings: the :class:`~handgrasp_ros.settings.GraspSettings` used (default: its
            defaults): ``gravity_direction``, ``mu``, ``model``, ``cone_facets``, ``cone``,
            ``compute_epsilon``, ``compute_volume``, ``wearer_max_cable_force_N``,
            ``fatigue_free_fraction`` (``fold`` and ``mode`` close the hand, not read here).
            ``cone``: ``pyramid`` (the linearised cone, fast; a "cannot hold" or "over the
            limit" is confirmed on the exact cone before it is reported, since the inscribed
            pyramid admits fewer forces) or ``exact`` (the exact Coulomb cone, SOCP, for both
            force problems); force closure and epsilon use the pyramid's primitive wrenches.
        extra_wrench: optional (6,) extra external wrench on the object [N; N m about
            the centroid], added to gravity.
        characteristic_length: torque scale L, m (default: the largest contact
            distance from the centroid, i.e. the object radius seen by the hand).
        torsion_gamma_m: soft-finger torsional coefficient, m (default 0.005).
        omega_s: (k, 3) per contact: angular velocity of its link per unit fold, rad, palm
            frame; the soft-finger torsion then enters the cable balance (cable_tension).
        changes: settings fields to change (``mu=0.3``): ``settings.with_(**changes)``.

    Returns:
        :class:`GraspResult`. Raises GraspInputError only for malformed input; an
        infeasible grasp or a solver failure is a result with a reason.
    """
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    contacts = tuple(contacts)
    s = (settings or DEFAULTS).with_(**changes) if changes else (settings or DEFAULTS)
    mu, cone_facets, cone, compute_epsilon = s.mu, s.cone_facets, s.cone, s.compute_epsilon
    c = _vec3(centroid, "object centroid")
    mdl = get_model(s.model, torsion_gamma_m)
    w_ext = gravity_wrench(mass, s.gravity_direction)
    if extra_wrench is not None:
        ew = np.asarray(extra_wrench, dtype=float).reshape(-1)
        if ew.shape != (6,) or not np.all(np.isfinite(ew)):
            raise GraspInputError(f"extra_wrench must be a finite 6-vector [N; N m], got {extra_wrench!r}")
        w_ext = w_ext + ew
    if j_s is not None and dx_ds is None:
        raise GraspInputError("j_s given without dx_ds (cable excursion per unit fold per finger, m)")
    P, N = _contact_arrays(contacts)
    k = len(contacts)
    r = P - c
    if characteristic_length is None:
        L = math.sqrt(float((r * r).sum(axis=1).max())) if k else 1.0
        L = L if L > 1e-9 else 1.0
    else:
        L = float(characteristic_length)
        if not np.isfinite(L) or L <= 0:
            raise GraspInputError(f"characteristic_length must be > 0 m, got {characteristic_length}")
    t1 = time.perf_counter()
    timings["inputs"] = t1 - t0
    common = dict(w_ext=w_ext, model=mdl.name, mu=float(mu), cone_facets=int(cone_facets), torque_scale_m=L,
                  cone=cone)

    if k == 0:
        holds, code, reason = decide([], mdl.name, mdl.min_contacts, None, None, False, 0)
        timings["total"] = time.perf_counter() - t0
        return GraspResult(contacts=contacts, forces=(), equilibrium=None, tension=None, force_closure=False,
                           force_closure_margin=0.0, epsilon=None, volume=None, sigma_min=0.0, holds=holds,
                           reason=reason, reason_code=code, timings_s=timings, **common)

    lin = mdl.cone(mu, cone_facets)
    exact = mdl.exact_cone(mu)
    G, B = grasp_map_and_bases(N, r, mdl.dim)
    t2 = time.perf_counter()
    timings["grasp_map"] = t2 - t1

    # frictionless contacts have no cone to linearise: nothing to confirm
    confirm = cone == "pyramid" and mdl.dim >= 3
    eq = min_norm_forces(G, B, mdl, exact if cone == "exact" else lin, w_ext)
    eq, eq_pyr, t_exact = confirm_on_exact(eq, not confirm or eq.feasible, lambda e: e.infeasible,
                                           lambda: min_norm_forces(G, B, mdl, exact, w_ext))
    t3 = time.perf_counter()
    timings["equilibrium"] = t3 - t2

    tension = ten_pyr = None
    if j_s is not None and eq.feasible:
        def tension_on(cn):
            return min_tension_forces(G, B, mdl, cn, w_ext, j_s, [ct.finger for ct in contacts], dx_ds, min_norm=eq,
                                      wearer_max_cable_force_N=s.wearer_max_cable_force_N,
                                      fatigue_free_fraction=s.fatigue_free_fraction, omega_s=omega_s)

        on_exact = eq.cone == "exact"
        tension = tension_on(exact if on_exact else lin)
        tension, ten_pyr, tx = confirm_on_exact(tension, not confirm or on_exact or tension.within_limit,
                                                lambda t: t.equilibrium.infeasible, lambda: tension_on(exact))
        t_exact += tx
    cone_decided = "exact" if cone == "exact" or eq_pyr is not None or ten_pyr is not None else "pyramid"
    t4 = time.perf_counter()
    timings["tension"] = t4 - t3
    timings["exact_confirmation"] = t_exact

    W = primitive_wrenches(G, lin, k)
    # one SVD (of the row-normalised W) gives the closure certificate and rank(W)
    fc, margin, rank = force_closure_rank(W)
    t5 = time.perf_counter()
    timings["force_closure"] = t5 - t4

    want_eps = fc if compute_epsilon is None else bool(compute_epsilon)
    eps = (ferrari_canny_epsilon(W, L) if fc else 0.0) if want_eps else None
    vol = wrench_hull_volume(W, L) if s.compute_volume else None
    smin = sigma_min(G, L)
    t6 = time.perf_counter()
    timings["quality"] = t6 - t5

    labels = [ct.link for ct in contacts]
    holds, code, reason = decide(labels, mdl.name, mdl.min_contacts, eq, tension, fc, rank)
    pyramid_code = code if cone == "pyramid" else None
    if eq_pyr is not None or ten_pyr is not None:  # what the pyramid alone would have said
        pyramid_code = decide(labels, mdl.name, mdl.min_contacts, eq_pyr or eq,
                              None if eq_pyr is not None else ten_pyr, fc, rank)[1]
    forces = tuple(
        ContactForce(finger=ct.finger, link=ct.link, force_N=eq.forces[i], normal_N=float(eq.normal_forces[i]),
                     tangential_N=eq.tangential_forces[i], torsion_Nm=float(eq.torsion_moments[i]))
        for i, ct in enumerate(contacts)
    )
    decider = tension.equilibrium if tension is not None else eq
    timings["total"] = time.perf_counter() - t0
    return GraspResult(contacts=contacts, forces=forces, equilibrium=eq, tension=tension, force_closure=fc,
                       force_closure_margin=margin, epsilon=eps, volume=vol, sigma_min=smin, holds=holds,
                       reason=reason, reason_code=code, timings_s=timings, cone_decided=cone_decided,
                       pyramid_reason_code=pyramid_code,
                       solver=decider.solver, **common)
