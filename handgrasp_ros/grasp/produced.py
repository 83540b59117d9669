"""The contact forces the hand produces at one pull: a compliant quasi-static grasp.

The friction-cone problems of :mod:`~handgrasp_ros.grasp.equilibrium` and
:mod:`~handgrasp_ros.grasp.cable_tension` ask whether *some* forces inside the cones balance the
load (weak stability, Pang & Trinkle). A hand applies one particular set: the one its mechanism
settles into under the cable tensions it is pulled with. The grasp is statically indeterminate,
so the forces follow from a stated compliance (Prattichizzo, Malvezzi & Bicchi's compliant-grasp
analysis; Ciocarlie & Allen 2009 for underactuated hands):

* each finger ``i`` is rigid but for its fold ``s_i``, which its cable drives with the constant
  generalised force ``Q_i = T_i dx_i/ds`` (a tension source: the cable adds no stiffness), between
  the fold's joint limits (a finger pushed open to its stop is held there rigidly); or, for the
  finger as printed (a tendon over every joint, :mod:`~handgrasp_ros.hand.tendon`;
  :class:`TendonJoints`), each of its joints ``j`` is a coordinate of its own, turned by
  ``Q_j = r_j T_i - k_j theta_j`` (the tendon's moment arm, the return cord's stiffness ``k_j``,
  which the tangent stiffness then includes): every joint balances its own torque,
  ``J_j^T f = r_j T - k_j theta_j``, instead of one fold torque per finger;
* each contact ``c`` is an elastic-plastic Coulomb contact between the finger (or the palm) and
  the object: normal force ``f_n = k_n max(d_n, 0)`` (it opens when the bodies separate),
  tangential force ``f_t = kappa k_n (d_t - s_c)`` while ``|f_t| <= mu f_n`` and sliding
  (``s_c``, the accumulated slip, grows) at ``|f_t| = mu f_n`` (:data:`CONTACT_STIFFNESS_N_PER_M`,
  :data:`TANGENTIAL_STIFFNESS_RATIO`);
* the object moves by a small twist ``u = (dx, dtheta)``; the relative displacement at a contact
  is ``d_c = j_c ds_i - A_c u`` with ``A_c = [I, -[r_c]x]`` (``r_c = p_c - centroid``).

Equilibrium of every free finger (``sum_{c on i} j_c . f_c = Q_i``) and of the object
(``sum_c A_c^T f_c = -w_ext``) is ``B^T f(B z) = [Q; w_ext]`` with ``z = (ds, u)`` and
``B_c = [.. j_c .. | -A_c]`` (with tendon joints ``z = (dtheta, u)``, ``j_c`` a contact's
velocity per radian of each joint proximal to its link, and ``B^T f + K dtheta = [Q; w_ext]``). The load follows the dynamic check's protocol
(:mod:`~handgrasp_ros.simulation.protocol`): the fingers squeeze the held object (``u = 0``) at the
pull, then the holder lets go: its force is taken away in :data:`LOAD_STEPS` increments, each
solved by Newton's method with the contacts' return mapping (the slip depends on the path). The
grasp **holds at that pull** when every step balances and the object settles within
:data:`SETTLE_LIMIT_M` and :data:`SETTLE_LIMIT_RAD` of where it was held: the range over which
the model's linearised contact geometry (fixed normals and points) still describes the grasp.
A larger settle, onto links it was not touching, may well end in a hold, but the model cannot
vouch for it (nor for one beyond the dynamic check's :data:`MAX_DISPLACEMENT_M` and
:data:`MAX_ROTATION_RAD`, where the object is moving away). With a transmission's tensions ``T = sigma P`` (shares
``sigma`` of one wearer's pull ``P``) it holds on a range of pulls: :func:`pull_range`
(squeezing harder can eject: the range may end below the wearer's maximum).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp.verdict import ReasonCode

#: Tangential over normal contact stiffness (Mindlin: 2(1 - nu) / (2 - nu) ~ 0.8 for nu ~ 0.35).
TANGENTIAL_STIFFNESS_RATIO: float = 0.8
#: Normal contact stiffness, N/m: a PLA fingertip on a rigid object (1 N compresses it 0.1 mm).
#: Only ratios of stiffnesses change the forces, except where a finger is pushed to a joint limit.
CONTACT_STIFFNESS_N_PER_M: float = 1e4
#: Singular values of the tangent stiffness below this fraction of the largest are free motions
#: of the mechanism (a finger held by a tension source has no stiffness of its own).
_FREE_MOTION: float = 1e-9
#: A free motion the load drives is taken as this long a step (then cut to the step limits).
_FREE_STEP: float = 1.0
#: Increments in which the holder's force is taken away at release.
LOAD_STEPS: int = 4
#: Newton iterations per increment, and the largest object motion of one iteration (m, rad).
_MAX_NEWTON: int = 80
_STEP_M: float = 1e-3
_STEP_RAD: float = 0.02
#: Object displacement (m) and rotation (rad) beyond which the object is moving away (the dynamic
#: check's thresholds).
MAX_DISPLACEMENT_M: float = 0.01
MAX_ROTATION_RAD: float = 0.1
#: Past this multiple of those thresholds the object is gone: the search along its path stops.
_GONE: float = 1.5
#: The settle (m, rad) within which the small-motion model vouches for a hold: ~10 % of a 3 cm
#: object, where the contact normals and points it linearises about have visibly changed. On the
#: agreement benchmark's tuning set (seeds 9000) every produced hold that settled less than this
#: held in the dynamic check (28 of 28); 14 of the 36 that settled farther dropped.
SETTLE_LIMIT_M: float = 0.003
SETTLE_LIMIT_RAD: float = 0.05
#: Finger that carries no cable (palm contacts).
PALM = "palm"


@dataclass(frozen=True)
class ProducedForces:
    """The forces the hand applies at one set of cable tensions, after release.

    Attributes:
        holds: every load step balanced and the object stayed in place.
        forces: (k, 3) force each contact applies to the object, N, palm frame (0 for an open one).
        normal_N: (k,) their normal components, N.
        open_contacts: indices of contacts that separated.
        slipping: indices of contacts at their friction limit (sliding).
        at_limit: fingers (or tendon joints) held by a joint stop (pushed open or closed to it).
        displacement_m, rotation_rad: how far the object moved from where it was held.
        reason: one line saying what happens.
    """

    holds: bool
    forces: np.ndarray
    normal_N: np.ndarray
    open_contacts: tuple[int, ...]
    slipping: tuple[int, ...]
    at_limit: tuple[str, ...]
    displacement_m: float
    rotation_rad: float
    reason: str

    @property
    def settle_ratio(self) -> float:
        """How far the object settled, over the limit a hold allows: the larger of
        displacement / :data:`SETTLE_LIMIT_M` and rotation / :data:`SETTLE_LIMIT_RAD`."""
        return max(self.displacement_m / SETTLE_LIMIT_M, self.rotation_rad / SETTLE_LIMIT_RAD)


def _newton_step(H: np.ndarray, r: np.ndarray, tol_r: float) -> np.ndarray:
    """The step ``dz`` with ``H dz = r`` where the grasp is stiff, and along each free motion of
    the mechanism (a null direction ``v`` of ``H``) a long step where the load does work on it (the object
    moves until a contact stops it; the caller cuts the step), none where it does not (a neutral
    motion, e.g. two tension sources pinching, stays where it is)."""
    U, sv, Vt = np.linalg.svd(H)
    stiff = sv > _FREE_MOTION * max(float(sv[0]) if sv.size else 0.0, 1e-300)
    rU = U.T @ r
    dz = Vt[stiff].T @ (rU[stiff] / sv[stiff])
    # along a free motion v the unbalanced load does the work v . r: move the way it pushes, once
    # the stiff part of the grasp is balanced (before, the contacts' states are still settling)
    rV = Vt @ r
    driven = ~stiff & (np.abs(rV) > tol_r)
    if driven.any() and float(np.linalg.norm(rU[stiff])) <= 1e-3 * float(np.linalg.norm(r)):
        dz = dz + _FREE_STEP * (Vt[driven].T @ np.sign(rV[driven]))
    return dz


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


@dataclass(frozen=True)
class TendonJoints:
    """The joints of tendon fingers as the coordinates of a :class:`CompliantGrasp` (module doc).

    Attributes:
        names: the joints, in coordinate order.
        finger: per joint the finger whose tendon turns it.
        moment_arm_m: per joint the tendon's moment arm ``r_j``, m.
        stiffness_Nm_per_rad: per joint the return cord's stiffness ``k_j``, N m/rad.
        theta_rad: per joint its angle in the grasp, rad (the cord's torque there is ``k_j theta_j``).
        room_rad: (n, 2) per joint how far it may open (< 0) and close (> 0) within its limits, rad.
    """

    names: tuple[str, ...]
    finger: tuple[str, ...]
    moment_arm_m: np.ndarray
    stiffness_Nm_per_rad: np.ndarray
    theta_rad: np.ndarray
    room_rad: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = len(self.names)
        for name in ("moment_arm_m", "stiffness_Nm_per_rad", "theta_rad"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float).reshape(n))
        room = np.tile([-np.inf, np.inf], (n, 1)) if self.room_rad is None else self.room_rad
        object.__setattr__(self, "room_rad", np.asarray(room, dtype=float).reshape(n, 2))
        if len(self.finger) != n:
            raise ValueError(f"TendonJoints: {len(self.finger)} fingers for {n} joints")


class CompliantGrasp:
    """The compliant system of one grasp (module doc), built once and solved for many pulls.

    Args:
        contacts: the contacts (point on the object, inward normal, finger).
        centroid: the object's centre of mass, m, palm frame.
        j_s: (k, 3) per contact its point's velocity per unit fold of its finger, m (0 on the palm);
            with ``joints``, (k, 3, n): per contact its velocity per radian of each joint, m/rad.
        dx_ds: per finger the cable excursion per unit fold, m (unused with ``joints``).
        w_ext: (6,) the external wrench on the object (gravity), N and N m about the centroid.
        mu: Coulomb friction coefficient.
        fold_room: per finger how far it may open (< 0) and close (> 0) from where it touches,
            unit fold (its joint limits); absent: unlimited.
        kappa: tangential / normal contact stiffness.
        k_n: normal contact stiffness, N/m.
        gaps: (k,) per contact the gap that must close before it presses, m (0 for a touching
            contact; > 0 for a link near the object, which the object may roll onto as it settles).
        joints: the coordinates are these tendon joints instead of one fold per finger.
    """

    def __init__(self, contacts: Sequence[Contact], centroid: np.ndarray, j_s: np.ndarray,
                 dx_ds: Mapping[str, float], w_ext: np.ndarray, mu: float,
                 fold_room: Mapping[str, tuple[float, float]] | None = None,
                 kappa: float = TANGENTIAL_STIFFNESS_RATIO, k_n: float = CONTACT_STIFFNESS_N_PER_M,
                 gaps: Sequence[float] | None = None, joints: TendonJoints | None = None) -> None:
        self.k = len(contacts)
        self.gaps = np.zeros(self.k) if gaps is None else np.maximum(np.asarray(gaps, dtype=float).reshape(self.k), 0.0)
        self.mu = float(mu)
        self.kappa = float(kappa)
        self.k_n = float(k_n)
        self.w_ext = np.asarray(w_ext, dtype=float)
        self.n = np.array([c.normal for c in contacts], dtype=float).reshape(self.k, 3)
        c_pt = np.asarray(centroid, dtype=float)
        if joints is None:  # one fold per finger that touches: Q_i = T_i dx_i/ds, no stiffness
            self.names = self.fingers = tuple(dict.fromkeys(c.finger for c in contacts if c.finger != PALM))
            nf = self.nf = len(self.fingers)
            self.per_tension = np.array([float(dx_ds[f]) for f in self.fingers])
            self.stiffness, self.preload = np.zeros(nf), np.zeros(nf)
            B = np.zeros((self.k, 3, nf + 6))
            for i, c in enumerate(contacts):
                if c.finger != PALM:
                    B[i, :, self.fingers.index(c.finger)] = j_s[i]
            room = fold_room or {}
            self.room = np.array([room.get(f, (-np.inf, np.inf)) for f in self.fingers], dtype=float).reshape(nf, 2)
        else:  # every joint its own: Q_j = r_j T - k_j theta_j, stiffness k_j
            self.names, self.fingers = tuple(joints.names), tuple(joints.finger)
            nf = self.nf = len(self.names)
            self.per_tension = joints.moment_arm_m.copy()
            self.stiffness = joints.stiffness_Nm_per_rad.copy()
            self.preload = self.stiffness * joints.theta_rad
            B = np.zeros((self.k, 3, nf + 6))
            B[:, :, :nf] = np.asarray(j_s, dtype=float).reshape(self.k, 3, nf)
            self.room = joints.room_rad.copy()
        for i, c in enumerate(contacts):
            B[i, :, nf:nf + 3] = -np.eye(3)
            B[i, :, nf + 3:] = _skew(np.asarray(c.point, dtype=float) - c_pt)  # -A_c = [-I, [r]x]
        self.B = B
        self._K = np.concatenate([self.stiffness, np.zeros(6)])  # the return cords' stiffness
        self._P_t = np.eye(3)[None] - np.einsum("ki,kj->kij", self.n, self.n)  # tangent-plane projectors

    # ------------------------------------------------------------------ contact law
    def _contact_forces(self, z: np.ndarray, slip: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Forces (k, 3) at displacement ``z`` with accumulated slips ``slip`` (k, 3), the slips
        they imply (return mapping), each contact's state (0 stick, 1 slide, 2 open) and its
        tangent stiffness (k, 3, 3)."""
        d = np.einsum("kim,m->ki", self.B, z)
        dn = np.einsum("ki,ki->k", d, self.n) - self.gaps
        fn = self.k_n * np.maximum(dn, 0.0)
        et = np.einsum("kij,kj->ki", self._P_t, d - slip)  # elastic tangential displacement
        ft_trial = self.kappa * self.k_n * et
        ft_norm = np.linalg.norm(ft_trial, axis=1)
        cap = self.mu * fn
        slide = ft_norm > cap
        scale = np.where(slide, cap / np.maximum(ft_norm, 1e-300), 1.0)
        ft = ft_trial * scale[:, None]
        new_slip = slip + np.where(slide[:, None], et * (1.0 - scale)[:, None], 0.0)
        F = fn[:, None] * self.n + ft
        state = np.where(dn < 0, 2, np.where(slide, 1, 0))  # touching (d_n = 0) is closed
        F[state == 2] = 0.0
        # an open contact has no tangential spring: it starts unstretched where the contact closes
        new_slip[state == 2] = d[state == 2]
        # tangent stiffness: stick K; slide: the normal row drives mu t, the tangential spring softened
        nn = np.einsum("ki,kj->kij", self.n, self.n)
        D = self.k_n * (nn + self.kappa * self._P_t)
        if slide.any():
            t = ft[slide] / np.maximum(np.linalg.norm(ft[slide], axis=1), 1e-300)[:, None]
            soft = (self.kappa * scale[slide])[:, None, None] * (self._P_t[slide] - np.einsum("ki,kj->kij", t, t))
            D[slide] = self.k_n * (nn[slide] + self.mu * np.einsum("ki,kj->kij", t, self.n[slide]) + soft)
        D[state == 2] = 0.0
        return F, new_slip, state, D

    # ------------------------------------------------------------------ one load state
    def _balance(self, z: np.ndarray, slip: np.ndarray, b: np.ndarray, released: bool, limit: np.ndarray):
        """Newton's method on ``B^T f(B z) = b`` (the object's twist free once ``released``).

        Each step is cut so that the object moves at most :data:`_STEP_M` / :data:`_STEP_RAD` (the
        contacts change state along the way) and so that a finger stops exactly at the joint limit it
        reaches (it is then held there, ``limit`` -1 / +1, until its stop would have to pull). Returns
        ``(z, slip, converged)``; not converged once the object has moved far beyond the thresholds."""
        nf = self.nf
        tol_r = 1e-9 * max(float(np.linalg.norm(b)), 1e-9)
        for _ in range(_MAX_NEWTON):
            F, new_slip, state, D = self._contact_forces(z, slip)
            r = b - np.einsum("kim,ki->m", self.B, F) - self._K * z
            free = np.concatenate([limit == 0, np.full(6, released)])
            if float(np.linalg.norm(r[free])) <= tol_r:
                R = -r[:nf]  # at a stop: the load its contacts put on it beyond the cable's
                leaves = ((limit < 0) & (R < -1e-12)) | ((limit > 0) & (R > 1e-12))
                if not leaves.any():
                    return z, new_slip, True
                limit[int(np.argmax(np.where(leaves, np.abs(R), -np.inf)))] = 0
                continue
            H = np.einsum("kim,kij,kjn->mn", self.B, D, self.B) + np.diag(self._K)
            dz = np.zeros(nf + 6)
            dz[free] = _newton_step(H[np.ix_(free, free)], r[free], tol_r)
            t = 1.0
            du, dth = float(np.linalg.norm(dz[nf:nf + 3])), float(np.linalg.norm(dz[nf + 3:]))
            if du > _STEP_M:
                t = _STEP_M / du
            if dth * t > _STEP_RAD:
                t = _STEP_RAD / dth
            stop, stop_at = -1, 0.0
            for i in np.flatnonzero((limit == 0) & (dz[:nf] != 0.0)):
                bound = self.room[i, 0] if dz[i] < 0 else self.room[i, 1]
                ti = (bound - z[i]) / dz[i]
                if ti < t:
                    t, stop, stop_at = max(ti, 0.0), int(i), bound
            z = z + t * dz
            if stop >= 0:
                z[stop] = stop_at
                limit[stop] = -1 if stop_at == self.room[stop, 0] else 1
            if not np.isfinite(z).all() or (float(np.linalg.norm(z[nf:nf + 3])) > _GONE * MAX_DISPLACEMENT_M
                                            or float(np.linalg.norm(z[nf + 3:])) > _GONE * MAX_ROTATION_RAD):
                return z, new_slip, False
        return z, slip, False

    def _moved(self, z: np.ndarray, limit_m: float, limit_rad: float) -> bool:
        return (float(np.linalg.norm(z[self.nf:self.nf + 3])) > limit_m
                or float(np.linalg.norm(z[self.nf + 3:])) > limit_rad)

    def _drive(self, tensions_N: Mapping[str, float]) -> np.ndarray:
        """``Q`` per coordinate: ``T_i dx_i/ds`` per fold, ``r_j T_i - k_j theta_j`` per tendon joint."""
        return np.array([float(tensions_N.get(f, 0.0)) for f in self.fingers]) * self.per_tension - self.preload

    def _squeeze(self, tensions_N: Mapping[str, float]):
        """The fingers pressing on the held object (``u = 0``): ``(b, z, slip, ok, limit)``."""
        b = np.concatenate([self._drive(tensions_N), self.w_ext])
        limit = np.zeros(self.nf, dtype=int)  # 0 free, -1 at the open stop, +1 at the closed stop
        z, slip, ok = self._balance(np.zeros(self.nf + 6), np.zeros((self.k, 3)), b, False, limit)
        return b, z, slip, ok, limit

    def squeeze(self, tensions_N: Mapping[str, float]) -> tuple[np.ndarray, bool]:
        """The forces (k, 3) the contacts apply to the object while it is still held in place
        with cable tensions ``tensions_N`` (before the release), and whether the fingers balanced."""
        _, z, slip, ok, _ = self._squeeze(tensions_N)
        return self._contact_forces(z, slip)[0], ok

    def forces_at(self, tensions_N: Mapping[str, float]) -> ProducedForces:
        """The forces the hand produces with cable tensions ``tensions_N`` (N per finger), after the
        squeeze of the held object and its release under gravity (module doc)."""
        nf = self.nf
        # squeeze the object while it is held, then take the holder's force away in increments
        b, z, slip, ok, limit = self._squeeze(tensions_N)
        F = self._contact_forces(z, slip)[0]
        held = b[nf:] - np.einsum("kim,ki->m", self.B[:, :, nf:], F)  # what the holder does
        for s in range(LOAD_STEPS):
            if not ok:
                break
            b_s = np.concatenate([b[:nf], self.w_ext - (1.0 - (s + 1) / LOAD_STEPS) * held])
            z, slip, ok = self._balance(z, slip, b_s, True, limit)
        F, _, state, _ = self._contact_forces(z, slip)
        fn = np.einsum("ki,ki->k", F, self.n)
        disp = float(np.linalg.norm(z[nf:nf + 3]))
        rot = float(np.linalg.norm(z[nf + 3:]))
        sliding = tuple(int(i) for i in np.flatnonzero(state == 1))
        opened = tuple(int(i) for i in np.flatnonzero(state == 2))
        stops = tuple(f for f, l in zip(self.names, limit) if l != 0)
        if self.k == 0 or (state == 2).all():
            holds, reason = False, "no contact presses on the object"
        elif not ok or self._moved(z, MAX_DISPLACEMENT_M, MAX_ROTATION_RAD):
            holds, reason = False, "the contact forces cannot balance the load: the object moves away"
            if sliding:
                reason += f" ({len(sliding)} contact(s) sliding)"
        elif self._moved(z, SETTLE_LIMIT_M, SETTLE_LIMIT_RAD):
            holds = False
            reason = (f"the object settles {1e3 * disp:.1f} mm and {rot:.3f} rad as it is let go: beyond the "
                      f"{1e3 * SETTLE_LIMIT_M:g} mm / {SETTLE_LIMIT_RAD:g} rad the small-motion model vouches for")
        else:
            holds = True
            reason = (f"holds with {len(sliding)} contact(s) at their friction limit" if sliding
                      else "holds: every contact force is inside its friction cone")
        return ProducedForces(holds=holds, forces=F, normal_N=fn, open_contacts=opened, slipping=sliding,
                              at_limit=stops, displacement_m=disp, rotation_rad=rot, reason=reason)


@dataclass(frozen=True)
class PullRange:
    """Where, in pull, a grasp holds with tensions ``shares x pull``.

    Attributes:
        least_pull_N: the least wearer's pull at which it holds, N (None: nowhere up to ``max_pull_N``).
        most_pull_N: the largest pull at which it still holds, N (``max_pull_N`` when it holds to the end).
        max_pull_N: the top of the range searched (the wearer's maximum), N.
        at_least: the forces at ``least_pull_N`` (or at ``max_pull_N`` when it holds nowhere).
        ejects_above: it holds, then stops holding below ``max_pull_N`` (squeezing harder ejects).
    """

    least_pull_N: float | None
    most_pull_N: float | None
    max_pull_N: float
    at_least: ProducedForces
    ejects_above: bool


def pull_range(grasp: CompliantGrasp, shares: Mapping[str, float], max_pull_N: float,
               n_grid: int = 12, rel_tol: float = 1e-3) -> PullRange:
    """The pulls ``P`` in ``[0, max_pull_N]`` at which the grasp holds with ``T_i = shares_i P``.

    A log-spaced scan (0, then ``n_grid`` pulls from ``1e-3 max_pull_N``) finds the first and the
    last holding pull; each edge is refined by bisection to ``rel_tol`` (relative). Where the
    holding pulls are not one interval (contacts that open or slide along the way), the range is
    the span from the first to the last holding pull found.
    """

    def at(P: float) -> ProducedForces:
        return grasp.forces_at({f: s * P for f, s in shares.items()})

    grid = np.concatenate([[0.0], max_pull_N * np.logspace(-3, 0, n_grid)])
    ok = [at(float(P)).holds for P in grid]
    if not any(ok):
        return PullRange(None, None, max_pull_N, at(max_pull_N), False)

    def edge(good: float, bad: float) -> float:
        """The last holding pull between ``good`` (holds) and ``bad`` (does not)."""
        while abs(bad - good) > rel_tol * max(abs(bad), abs(good)):
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if at(mid).holds else (good, mid)
        return good

    i0 = ok.index(True)
    i1 = len(ok) - 1 - ok[::-1].index(True)
    least = 0.0 if i0 == 0 else edge(float(grid[i0]), float(grid[i0 - 1]))
    ejects = i1 < len(grid) - 1
    most = edge(float(grid[i1]), float(grid[i1 + 1])) if ejects else max_pull_N
    return PullRange(least, most, max_pull_N, at(least), ejects)


@dataclass(frozen=True)
class HoldingVerdict:
    """The verdict on the forces the hand produces.

    Attributes:
        holds: it holds at the pull the wearer is told, within the fatigue-free limit.
        reason_code, reason: why (not).
        transmission: how the pull was split; shares: each finger's fraction of it.
        least_pull_N: the least wearer's pull at which it holds, N (None: none up to the maximum).
        most_pull_N: the largest pull at which it still holds, N.
        ejects_above: it stops holding above ``most_pull_N`` (below the wearer's maximum).
        pull_N: the pull the wearer is told, ``PULL_MARGIN`` (:mod:`handgrasp_ros.holding`) x
            ``least_pull_N``, N (None when it does not hold there).
        limit_N: the wearer's fatigue-free limit, N.
        tensions_N: per finger the cable tension at ``pull_N`` (or at the maximum), N.
        contacts: every contact of the compliant model: the grasp's, then the links near the
            object that it may settle onto (``forces`` rows follow this order).
        forces: what the contacts do at that pull (:class:`ProducedForces`; at the least pull when
            the range is too narrow, at the maximum when it holds nowhere).
    """

    holds: bool
    reason_code: ReasonCode
    reason: str
    transmission: str
    shares: dict[str, float]
    least_pull_N: float | None
    most_pull_N: float | None
    ejects_above: bool
    pull_N: float | None
    limit_N: float
    tensions_N: dict[str, float]
    contacts: tuple[Contact, ...]
    forces: ProducedForces | None

    def to_dict(self) -> dict:
        """JSON-ready (the forces as lists)."""
        f = self.forces
        return {
            "holds": self.holds, "reason_code": self.reason_code.value, "reason": self.reason,
            "transmission": self.transmission, "shares": self.shares, "least_pull_N": self.least_pull_N,
            "most_pull_N": self.most_pull_N, "ejects_above": self.ejects_above, "pull_N": self.pull_N,
            "limit_N": self.limit_N,
            "tensions_N": self.tensions_N,
            "contacts": [{"link": c.link, "finger": c.finger, "point": [float(v) for v in c.point],
                          "normal": [float(v) for v in c.normal]} for c in self.contacts],
            "forces_N": None if f is None else [[float(v) for v in row] for row in f.forces],
            "sliding_contacts": None if f is None else list(f.slipping),
            "open_contacts": None if f is None else list(f.open_contacts),
            "fingers_at_stop": None if f is None else list(f.at_limit),
        }
