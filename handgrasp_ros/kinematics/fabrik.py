"""Constrained FABRIK for one finger: a target point (palm frame, m) -> joint angles within limits.

A finger is a planar serial chain in its finger frame (``base_xyz``/``base_rpy`` of the
config): straight along local +x, flexing about local +y toward local -z. The solver works
in the finger plane with coordinates ``u = x_f`` and ``w = -z_f`` (m), where a link at
cumulative angle ``phi`` points along ``(cos phi, sin phi)`` and a positive joint angle
bends toward the palmar side (Hwang 2025's ``seg_end = base + L (cos th, 0, -sin th)``).

Algorithm (FABRIK with joint limits, Aristidou & Lasenby 2011; Hwang 2025's
``forwardReach``/``backwardReach``/``fabrikStep`` with ``findAngle`` clamping):

1. **Seed** — the configuration on the finger's own cam line (``theta = (dtheta/ds) s``)
   whose tip is nearest the target (a precomputed table). A seed that already bends the
   way the limits allow is what keeps one-sided (flexion-only) limits from trapping the
   chain in the straight pose.
2. **FABRIK iterations** — forward reach (tip pinned to the target, links placed back to
   the base, each relative angle clamped to its joint's [lo, hi] on the circle, nearest
   bound first), backward reach (base pinned, same clamping), until the tip is within
   ``tolerance`` or the error stops shrinking.
3. **Closed-form refinement** — for 2- and 3-link chains the tip position fixes the
   configuration up to the distal link's absolute angle ``phi``; from FABRIK's ``phi`` the
   2-link sub-problem gives the exact angles, kept only if every joint is inside its limits.
   When that fails, ``phi`` is scanned over its whole range and refined by golden section.
4. **Nearest configuration** — when nothing within the limits reaches the target, the
   bounded minimisation of the tip distance (coarse grid over the joint box, then
   projected Gauss-Newton from the best cells) returns the closest configuration with
   ``reachable=False``. Nothing raises for a finite target.

Targets off the finger plane are projected onto it (``projected=True`` and
``off_plane_distance`` in m); ``residual`` is the in-plane distance between the achieved
tip and the projected target, m.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.chain import HandTree, PlanarChain, plane_links, plane_points, plane_tip, plane_tips
from handgrasp_ros.hand.config import FingerConfig, HandConfig, load_hand_config

_TWO_PI = 2.0 * math.pi
#: A target farther than this off the finger plane (m) is reported as projected.
PROJECTION_EPS = 1e-9
#: Cam-line seeds per finger (fold s = 0, 1/(n-1), ..., 1).
_N_SEEDS = 9


@dataclass(frozen=True)
class IKResult:
    """One finger's inverse-kinematics solution.

    Attributes:
        angles: joint angles, rad, the finger's joint order (MCP first), within the limits.
        tip: achieved fingertip position, palm frame, m.
        residual: distance from ``tip`` to the (projected) target, m.
        iterations: solver iterations used (FABRIK passes plus refinement steps).
        reachable: True when ``residual <= tolerance``; False means no configuration within
            the limits reaches the target and ``angles`` is the closest one found.
        projected: the target was off the finger plane and was projected onto it.
        off_plane_distance: distance of the target from the finger plane, m.
        finger: finger name.
    """

    angles: tuple[float, ...]
    tip: tuple[float, float, float]
    residual: float
    iterations: int
    reachable: bool
    projected: bool
    off_plane_distance: float
    finger: str


_RESULT_FIELDS = ("angles", "tip", "residual", "iterations", "reachable", "projected", "off_plane_distance", "finger")


def _make_result(*values) -> IKResult:
    """An :class:`IKResult` without the frozen dataclass's per-field ``object.__setattr__`` (~3 us -> ~1 us)."""
    r = object.__new__(IKResult)
    r.__dict__.update(zip(_RESULT_FIELDS, values))
    return r


class FingerChain:
    """FABRIK's 2-D view of one finger's planar chain: plane transform, FK, limits (plain floats).

    Args:
        finger: the finger's configuration (joint limits in rad, cam ratios).
        chain: the finger's :class:`~handgrasp_ros.hand.chain.PlanarChain` (base point, plane
            axes and link lengths, m, from the URDF). :class:`HandgraspError` with the reason
            when it is not a straight planar finger (FABRIK's model).
    """

    def __init__(self, finger: FingerConfig, chain: PlanarChain) -> None:
        plane = chain.plane()
        if isinstance(plane, str):
            raise HandgraspError(f"{finger.name}: FABRIK needs a straight planar finger: {plane}")
        ex, ew, ey, lengths = plane
        self.finger = finger
        self.name = finger.name
        self.n = finger.n_joints
        self.L: tuple[float, ...] = lengths
        self.lo: tuple[float, ...] = tuple(float(a) for a, _ in finger.joint_limits)
        self.hi: tuple[float, ...] = tuple(float(b) for _, b in finger.joint_limits)
        # Each relative angle is wrapped to [mid - pi, mid + pi) before clamping, so an
        # out-of-range angle snaps to the bound nearest on the circle (Hwang 2025's findAngle).
        self.mid: tuple[float, ...] = tuple(0.5 * (a + b) for a, b in zip(self.lo, self.hi))
        self.b = chain.o0
        # palm-frame directions of the plane: u along ex, w along ew (= -z of the finger frame
        # of the config), the off-plane coordinate along the joint axis ey
        self._ex, self._ew, self._ey = ex, ew, ey
        #: the flexion axis (palm frame), normal to the finger plane
        self.axis = ey
        self.reach = sum(self.L)
        ratios = [float(r) for r in finger.joint_per_fold]
        self.seeds: list[tuple[tuple[float, ...], float, float]] = []
        for i in range(_N_SEEDS):
            s = i / (_N_SEEDS - 1)
            th = tuple(min(h, max(l, r * s)) for r, l, h in zip(ratios, self.lo, self.hi))
            u, w = self.tip_plane(th)
            self.seeds.append((th, u, w))

    # -- frames ---------------------------------------------------------------------------
    def to_plane(self, p: Sequence[float]) -> tuple[float, float, float]:
        """Palm-frame point (m) -> finger-plane (u, w) and signed off-plane distance (m)."""
        dx, dy, dz = float(p[0]) - self.b[0], float(p[1]) - self.b[1], float(p[2]) - self.b[2]
        ex, ey, ew = self._ex, self._ey, self._ew
        u = ex[0] * dx + ex[1] * dy + ex[2] * dz
        y = ey[0] * dx + ey[1] * dy + ey[2] * dz
        w = ew[0] * dx + ew[1] * dy + ew[2] * dz
        return u, w, y

    def to_palm(self, u: float, w: float) -> tuple[float, float, float]:
        """Finger-plane (u, w), m -> palm-frame point, m."""
        ex, ew, b = self._ex, self._ew, self.b
        return (b[0] + u * ex[0] + w * ew[0], b[1] + u * ex[1] + w * ew[1], b[2] + u * ex[2] + w * ew[2])

    # -- kinematics -----------------------------------------------------------------------
    def tip_plane(self, theta: Sequence[float]) -> tuple[float, float]:
        """Tip (u, w) in the finger plane, m, for joint angles theta (rad): the planar chain's
        ``sum_k L_k (cos phi_k, sin phi_k)`` with ``phi_k = theta_0 + ... + theta_k``."""
        return plane_tip(self.L, theta)

    def tip_palm(self, theta: Sequence[float]) -> tuple[float, float, float]:
        """Fingertip position in the palm frame, m."""
        return self.to_palm(*self.tip_plane(theta))

    def within_limits(self, theta: Sequence[float], eps: float = 1e-12) -> bool:
        return all(l - eps <= t <= h + eps for t, l, h in zip(theta, self.lo, self.hi))

    def clamp(self, theta: Sequence[float]) -> tuple[float, ...]:
        return tuple(min(h, max(l, float(t))) for t, l, h in zip(theta, self.lo, self.hi))


class FabrikSolver:
    """Constrained FABRIK for every finger of a hand.

    Args:
        config: the hand description (default: the package's ``config/raptor_hand.yaml``).
        tolerance: tip distance that counts as reached, m.
        max_iterations: cap on FABRIK iterations (one forward plus one backward reach) per solve.
        chains: the fingers' planar chains (e.g. ``HandKinematics.planar_chains``); default:
            from the URDF generated from ``config``.
    """

    def __init__(self, config: HandConfig | None = None, tolerance: float = 1e-4, max_iterations: int = 30,
                 chains: Mapping[str, PlanarChain | str] | None = None) -> None:
        if not (math.isfinite(tolerance) and tolerance > 0):
            raise HandgraspError(f"FABRIK tolerance must be a positive length in m, got {tolerance}")
        if int(max_iterations) < 1:
            raise HandgraspError(f"FABRIK max_iterations must be >= 1, got {max_iterations}")
        self.config = config if config is not None else load_hand_config()
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.chains, self.declined = finger_chains(self.config, chains)

    def chain(self, finger: str) -> FingerChain:
        """The finger's FABRIK chain; :class:`HandgraspError` for an unknown finger or one whose
        chain FABRIK cannot model (the reason in :attr:`declined`)."""
        try:
            return self.chains[finger]
        except KeyError:
            if finger in self.declined:
                raise HandgraspError(self.declined[finger]) from None
            raise HandgraspError(f"unknown finger '{finger}' (known: {', '.join(self.chains)})") from None

    # -- public ---------------------------------------------------------------------------
    def solve(self, finger: str, target: Sequence[float], seed: Sequence[float] | None = None) -> IKResult:
        """Joint angles of ``finger`` (rad) putting its tip at ``target`` (palm frame, m).

        ``seed`` (rad, optional) replaces the cam-line seed. Raises :class:`HandgraspError`
        only for an unknown finger or a non-finite target.
        """
        c = self.chain(finger)
        if len(target) != 3:
            raise HandgraspError(f"IK target must have 3 coordinates (m), got {len(target)}")
        tu, tw, y = c.to_plane(target)
        if not (math.isfinite(tu) and math.isfinite(tw) and math.isfinite(y)):
            raise HandgraspError(f"IK target {list(target)} is not finite")
        tol = self.tolerance
        if seed is None:
            theta = _seed(c, tu, tw)
        else:
            if len(seed) != c.n:
                raise HandgraspError(f"{finger}: seed needs {c.n} angles, got {len(seed)}")
            theta = list(c.clamp(seed))
        theta, it, err = (_fabrik3 if c.n == 3 else _fabrik)(c, tu, tw, theta, tol, self.max_iterations)
        if err > tol:
            # a target beyond full reach cannot be hit: go straight to the nearest configuration
            th2, k = _closed_form(c, tu, tw, theta, tol, scan=math.hypot(tu, tw) <= c.reach + tol)
            it += k
            if th2 is not None:
                theta = th2
                u, w = c.tip_plane(theta)
                err = math.hypot(u - tu, w - tw)
            if err > tol:
                th3, e3, k = nearest_configuration(c, tu, tw)
                it += k
                if e3 < err:
                    theta, err = list(th3), e3
        u, w = c.tip_plane(theta)
        err = math.hypot(u - tu, w - tw)
        off = abs(y)
        return _make_result(tuple(theta), c.to_palm(u, w), err, it, err <= tol, off > PROJECTION_EPS, off, finger)


def finger_chains(config: HandConfig, chains: Mapping[str, PlanarChain | str] | None = None
                  ) -> tuple[dict[str, FingerChain], dict[str, str]]:
    """FABRIK chains of a hand's fingers from their planar chains (default: of the URDF generated
    from ``config``), and per finger without one the reason."""
    if chains is None:
        chains = HandTree.from_config(config).finger_chains(config)
    out: dict[str, FingerChain] = {}
    declined: dict[str, str] = {}
    for f in config.fingers:
        pc = chains.get(f.name, f"{f.name}: no planar chain given")
        if isinstance(pc, str):
            declined[f.name] = f"{f.name}: FABRIK needs a planar finger: {pc}"
            continue
        try:
            out[f.name] = FingerChain(f, pc)
        except HandgraspError as e:
            declined[f.name] = str(e)
    return out, declined


# -- FABRIK -------------------------------------------------------------------------------
def _clamp_rel(th: float, lo: float, hi: float, mid: float) -> float:
    """Relative joint angle (rad) wrapped around ``mid`` and clamped to [lo, hi]."""
    th = (th - mid + math.pi) % _TWO_PI - math.pi + mid
    return lo if th < lo else hi if th > hi else th


def _fabrik(c: FingerChain, tu: float, tw: float, theta: list[float], tol: float,
            max_iter: int) -> tuple[list[float], int, float]:
    """Constrained FABRIK iterations in the finger plane from ``theta`` (rad).

    Returns the angles, the iterations used and the tip error, m. Stops at ``tol``, at
    ``max_iter`` or when an iteration shrinks the error by less than 1 %.
    """
    n, L, lo, hi, mid = c.n, c.L, c.lo, c.hi, c.mid
    cos, sin, atan2 = math.cos, math.sin, math.atan2
    pu, pw = plane_points(L, theta)  # joint positions P_0 (base) .. P_n (tip)
    err = math.hypot(pu[n] - tu, pw[n] - tw)
    it = 0
    while err > tol and it < max_iter:
        it += 1
        # forward reach: tip on the target, back toward the base
        pu[n], pw[n] = tu, tw
        phi_next = 0.0
        for k in range(n - 1, -1, -1):
            phi_k = atan2(pw[k + 1] - pw[k], pu[k + 1] - pu[k])
            if k < n - 1:
                phi_k = phi_next - _clamp_rel(phi_next - phi_k, lo[k + 1], hi[k + 1], mid[k + 1])
            pu[k] = pu[k + 1] - L[k] * cos(phi_k)
            pw[k] = pw[k + 1] - L[k] * sin(phi_k)
            phi_next = phi_k
        # backward reach: base pinned, out to the tip
        pu[0] = pw[0] = 0.0
        phi_prev = 0.0
        for k in range(n):
            phi_k = atan2(pw[k + 1] - pw[k], pu[k + 1] - pu[k])
            th = _clamp_rel(phi_k - phi_prev, lo[k], hi[k], mid[k])
            theta[k] = th
            phi_prev += th
            pu[k + 1] = pu[k] + L[k] * cos(phi_prev)
            pw[k + 1] = pw[k] + L[k] * sin(phi_prev)
        new_err = math.hypot(pu[n] - tu, pw[n] - tw)
        if new_err > tol:
            # closed-form refinement from FABRIK's distal angle: exact when within limits
            snap = _snap(c, tu, tw, theta)
            if snap is not None:
                return snap, it, 0.0
            if new_err > 0.99 * err:
                return theta, it, new_err
        err = new_err
    return theta, it, err


def _fabrik3(c: FingerChain, tu: float, tw: float, theta: list[float], tol: float,
             max_iter: int) -> tuple[list[float], int, float]:
    """:func:`_fabrik` unrolled for a 3-link chain (the same passes, plain floats, ~3x faster)."""
    L0, L1, L2 = c.L
    lo0, lo1, lo2 = c.lo
    hi0, hi1, hi2 = c.hi
    m0, m1, m2 = c.mid
    cos, sin, atan2, hypot = math.cos, math.sin, math.atan2, math.hypot
    pi, tp = math.pi, _TWO_PI
    t0, t1, t2 = theta
    (_, u1, u2, u3), (_, w1, w2, w3) = plane_points(c.L, theta)
    err = hypot(u3 - tu, w3 - tw)
    it = 0
    while err > tol and it < max_iter:
        it += 1
        # forward reach: tip on the target; place P2, then P1 with the DIP angle clamped
        # (the forward placement of P0 is discarded by the backward reach, so it is skipped)
        p2 = atan2(tw - w2, tu - u2)
        u2, w2 = tu - L2 * cos(p2), tw - L2 * sin(p2)
        p1 = atan2(w2 - w1, u2 - u1)
        t2 = (p2 - p1 - m2 + pi) % tp - pi + m2
        t2 = lo2 if t2 < lo2 else hi2 if t2 > hi2 else t2
        p1 = p2 - t2
        u1, w1 = u2 - L1 * cos(p1), w2 - L1 * sin(p1)
        # backward reach: base pinned at the origin, each relative angle clamped
        t0 = (atan2(w1, u1) - m0 + pi) % tp - pi + m0
        t0 = lo0 if t0 < lo0 else hi0 if t0 > hi0 else t0
        u1, w1 = L0 * cos(t0), L0 * sin(t0)
        t1 = (atan2(w2 - w1, u2 - u1) - t0 - m1 + pi) % tp - pi + m1
        t1 = lo1 if t1 < lo1 else hi1 if t1 > hi1 else t1
        p1 = t0 + t1
        u2, w2 = u1 + L1 * cos(p1), w1 + L1 * sin(p1)
        t2 = (atan2(tw - w2, tu - u2) - p1 - m2 + pi) % tp - pi + m2
        t2 = lo2 if t2 < lo2 else hi2 if t2 > hi2 else t2
        p2 = p1 + t2
        u3, w3 = u2 + L2 * cos(p2), w2 + L2 * sin(p2)
        new_err = hypot(u3 - tu, w3 - tw)
        if new_err > tol:
            snap = _snap(c, tu, tw, [t0, t1, t2])
            if snap is not None:
                return snap, it, 0.0
            if new_err > 0.99 * err:
                return [t0, t1, t2], it, new_err
        err = new_err
    return [t0, t1, t2], it, err


def _seed(c: FingerChain, tu: float, tw: float) -> list[float]:
    """The cam-line configuration (rad) whose tip is nearest (tu, tw)."""
    best = c.seeds[0][0]
    bd = math.inf
    for th, u, w in c.seeds:
        d = (u - tu) * (u - tu) + (w - tw) * (w - tw)
        if d < bd:
            bd, best = d, th
    return list(best)


def _snap(c: FingerChain, tu: float, tw: float, theta: list[float]) -> list[float] | None:
    """Exact angles reaching (tu, tw) with the distal absolute angle of ``theta``, if within limits."""
    if c.n == 3:
        r = _from_phi(c, tu, tw, theta[0] + theta[1] + theta[2])
        if r is not None and r[1] <= 1e-12:
            lo, hi = c.lo, c.hi
            return [lo[k] if x < lo[k] else hi[k] if x > hi[k] else x for k, x in enumerate(r[0])]
        return None
    if c.n == 2:
        r2 = _two_link(c, tu, tw, 0)
        if r2 is not None and r2[2] <= 1e-12:
            return list(c.clamp(r2[:2]))
    return None


# -- closed-form refinement ---------------------------------------------------------------
def _two_link(c: FingerChain, wu: float, ww: float, i0: int) -> tuple[float, float, float] | None:
    """Joints i0, i0+1 putting the end of link i0+1 at (wu, ww) (plane, from the base).

    Returns (theta_i0, theta_i0+1, violation) for the elbow branch with the smaller limit
    violation (rad), or None when the point is out of the 2-link annulus.
    """
    L1, L2 = c.L[i0], c.L[i0 + 1]
    r2 = wu * wu + ww * ww
    cth = (r2 - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
    if cth > 1.0:
        if cth > 1.0 + 1e-9:
            return None
        cth = 1.0
    elif cth < -1.0:
        if cth < -1.0 - 1e-9:
            return None
        cth = -1.0
    best = None
    a = math.atan2(ww, wu)
    lo0, hi0, lo1, hi1, m0 = c.lo[i0], c.hi[i0], c.lo[i0 + 1], c.hi[i0 + 1], c.mid[i0]
    for sgn in (1.0, -1.0):
        t2 = sgn * math.acos(cth)
        t1 = a - math.atan2(L2 * math.sin(t2), L1 + L2 * math.cos(t2))
        t1 = (t1 - m0 + math.pi) % _TWO_PI - math.pi + m0
        v = max(0.0, lo0 - t1, t1 - hi0, lo1 - t2, t2 - hi1)
        if v == 0.0:
            return t1, t2, 0.0  # the first branch within limits (flexion-only limits: sgn = +1)
        if best is None or v < best[2]:
            best = (t1, t2, v)
    return best


def _from_phi(c: FingerChain, tu: float, tw: float, phi: float) -> tuple[list[float], float] | None:
    """3-link angles with distal absolute angle ``phi`` (rad) reaching (tu, tw), and the limit violation."""
    L3 = c.L[2]
    sol = _two_link(c, tu - L3 * math.cos(phi), tw - L3 * math.sin(phi), 0)
    if sol is None:
        return None
    t1, t2, v = sol
    t3 = phi - t1 - t2
    t3 = (t3 - c.mid[2] + math.pi) % _TWO_PI - math.pi + c.mid[2]
    v = max(v, c.lo[2] - t3, t3 - c.hi[2])
    return [t1, t2, t3], v


def _closed_form(c: FingerChain, tu: float, tw: float, theta: list[float],
                 tol: float, scan: bool = True) -> tuple[list[float] | None, int]:
    """Exact angles within limits reaching (tu, tw), near ``theta`` when possible; (None, steps) if none found."""
    if c.n == 2:
        sol = _two_link(c, tu, tw, 0)
        if sol is not None and sol[2] <= 1e-12:
            return c.clamp(sol[:2]), 1  # type: ignore[return-value]
        return None, 1
    if c.n != 3:
        return None, 0
    steps = 1
    phi0 = theta[0] + theta[1] + theta[2]
    r = _from_phi(c, tu, tw, phi0)
    if r is not None and r[1] <= 1e-12:
        return list(c.clamp(r[0])), steps
    if not scan:
        return None, steps
    # scan the distal angle over its whole range, then refine the least-violating sample
    plo, phi_hi = sum(c.lo), sum(c.hi)
    m = 48
    samples = []
    for i in range(m + 1):
        phi = plo + (phi_hi - plo) * i / m
        r = _from_phi(c, tu, tw, phi)
        steps += 1
        v = math.inf if r is None else r[1]
        if v <= 1e-12:
            return list(c.clamp(r[0])), steps  # type: ignore[index]
        samples.append((v, phi))
    # golden section on the violation around each finite local minimum of the scan
    h = (phi_hi - plo) / m
    cands = sorted(s for s in samples if math.isfinite(s[0]))[:3]
    g = (math.sqrt(5.0) - 1.0) / 2.0

    def viol(phi: float) -> float:
        rr = _from_phi(c, tu, tw, phi)
        return math.inf if rr is None else rr[1]

    for _, phic in cands:
        a, b = phic - h, phic + h
        x1, x2 = b - g * (b - a), a + g * (b - a)
        f1, f2 = viol(x1), viol(x2)
        for _ in range(40):
            steps += 1
            if f1 <= 1e-12 or f2 <= 1e-12:
                break
            if f1 < f2:
                b, x2, f2 = x2, x1, f1
                x1 = b - g * (b - a)
                f1 = viol(x1)
            else:
                a, x1, f1 = x1, x2, f2
                x2 = a + g * (b - a)
                f2 = viol(x2)
        phi = x1 if f1 <= f2 else x2
        rr = _from_phi(c, tu, tw, phi)
        if rr is not None:
            th = list(c.clamp(rr[0]))
            u, w = c.tip_plane(th)
            if math.hypot(u - tu, w - tw) <= tol:
                return th, steps
    return None, steps


# -- nearest configuration (unreachable targets) -------------------------------------------
def _chol_solve(A: list[list[float]], b: list[float]) -> list[float] | None:
    """Solve A x = b for a small symmetric A by Cholesky; None when A is not positive definite."""
    n = len(b)
    Lm = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = A[i][j] - sum(Lm[i][k] * Lm[j][k] for k in range(j))
            if i == j:
                if s <= 1e-30:
                    return None
                Lm[i][i] = math.sqrt(s)
            else:
                Lm[i][j] = s / Lm[j][j]
    y = [0.0] * n
    for i in range(n):
        y[i] = (b[i] - sum(Lm[i][k] * y[k] for k in range(i))) / Lm[i][i]
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        x[i] = (y[i] - sum(Lm[k][i] * x[k] for k in range(i + 1, n))) / Lm[i][i]
    return x


def _dist2(c: FingerChain, th: Sequence[float], tu: float, tw: float) -> float:
    u, w = c.tip_plane(th)
    return (u - tu) * (u - tu) + (w - tw) * (w - tw)


def _projected_newton(c: FingerChain, tu: float, tw: float, th: list[float],
                      max_iter: int = 50) -> tuple[list[float], float, int]:
    """Minimise ``|tip(theta) - t|^2 / 2`` over the joint box by projected Newton (exact Hessian)."""
    n, L, lo, hi = c.n, c.L, c.lo, c.hi
    steps = 0
    f = 0.5 * _dist2(c, th, tu, tw)
    for _ in range(max_iter):
        steps += 1
        cu, sw = plane_links(L, th)
        SC = [0.0] * (n + 1)
        SS = [0.0] * (n + 1)
        for k in range(n - 1, -1, -1):
            SC[k] = SC[k + 1] + cu[k]
            SS[k] = SS[k + 1] + sw[k]
        eu, ew = SC[0] - tu, SS[0] - tw
        # tip Jacobian column k: (-SS_k, SC_k); second derivatives use the suffix max(k, l)
        g = [-SS[k] * eu + SC[k] * ew for k in range(n)]
        free = [k for k in range(n)
                if not ((th[k] <= lo[k] + 1e-14 and g[k] > 0) or (th[k] >= hi[k] - 1e-14 and g[k] < 0))]
        if not free or max(abs(g[k]) for k in free) < 1e-18:
            break
        H = [[SS[k] * SS[l] + SC[k] * SC[l] - eu * SC[max(k, l)] - ew * SS[max(k, l)] for l in free] for k in free]
        gf = [-g[k] for k in free]
        mu = 0.0
        d = _chol_solve(H, gf)
        while d is None:
            mu = 1e-8 if mu == 0.0 else mu * 10.0
            d = _chol_solve([[H[i][j] + (mu if i == j else 0.0) for j in range(len(free))] for i in range(len(free))], gf)
        t = 1.0
        accepted = False
        for _ls in range(30):
            cand = list(th)
            for i, k in enumerate(free):
                v = th[k] + t * d[i]
                cand[k] = lo[k] if v < lo[k] else hi[k] if v > hi[k] else v
            fc = 0.5 * _dist2(c, cand, tu, tw)
            if fc < f:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            break
        moved = max(abs(a - b) for a, b in zip(cand, th))
        decrease = f - fc
        th, f = cand, fc
        if moved < 1e-14 or decrease < 1e-30:
            break
    return th, math.sqrt(2.0 * f), steps


def nearest_configuration(c: FingerChain, tu: float, tw: float, grid: int = 9,
                          starts: int = 4) -> tuple[tuple[float, ...], float, int]:
    """The joint angles within limits whose tip is closest to (tu, tw) (finger plane, m).

    Bounded minimisation of ``|tip(theta) - t|^2``: a coarse grid over the joint box, then
    projected Newton (exact Hessian, active bounds frozen, backtracking) from the best
    ``starts`` cells. Returns (angles in rad, distance in m, steps).
    """
    n = c.n
    lo = np.asarray(c.lo)
    hi = np.asarray(c.hi)
    L = np.asarray(c.L)
    axes = [np.linspace(lo[k], hi[k], grid) for k in range(n)]
    TH = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, n)
    U, W = plane_tips(L, TH)
    d2 = (U - tu) ** 2 + (W - tw) ** 2
    order = np.argsort(d2)[:starts]
    best_th: tuple[float, ...] = tuple(float(x) for x in TH[order[0]])
    best_e = math.sqrt(float(d2[order[0]]))
    steps = 0
    for idx in order:
        th, e, k = _projected_newton(c, tu, tw, [float(x) for x in TH[idx]])
        steps += k
        if e < best_e:
            best_th, best_e = tuple(th), e
    return best_th, best_e, steps
