"""First contact: close each finger along its cam path until it touches the object.

A finger's joints follow its fold ``s``: ``theta = (dtheta/ds) s``. The first contact is the
smallest ``s`` in ``[0, s_max]`` at which a link of the finger comes within ``gap_tol`` (m) of
the object. It is found by **conservative advancement**, which can never step past a thin
plate or a corner:

* a point of link ``j`` moves, per unit fold, at most
  ``V_j = sum_{k <= j} |dtheta_k/ds| (sum_{m=k}^{j-1} l_m + reach_j)``
  (``l_m``: distance from joint ``m`` to joint ``m+1``; ``reach_j``: farthest point of link
  ``j``'s collision shapes from its joint), so with distance ``d_j`` at fold ``s`` the link
  cannot touch before ``s + d_j / V_j``;
* each link keeps a certified horizon ``h_j`` (``d_j > gap_tol / 2`` on ``[0, h_j)``); the
  finger is collision free on ``[0, min_j h_j]``; the link with the smallest horizon is
  re-measured there, until a link is within ``gap_tol`` (contact) or every horizon passes
  ``s_max`` (no contact). Each step is the longer of two certified steps:

  - Lipschitz: ``(d_j - gap_tol/2) / V_j``;
  - second order, for a link that is one capsule on a revolute chain: with ``n`` the unit
    direction from the link's witness point to the object's, the object lies in
    ``n . x >= c`` (``c``: its support, exact from coal's witness for one convex part, else the
    minimum over its vertices) and the capsule in ``n . x <= max_i n . e_i(s) + r`` (axis ends
    ``e_i``), so ``d >= c - r - max_i n . e_i(s)``; with ``A_i`` a bound of
    ``|d^2 e_i / ds^2|`` from the joint rates and lever arms (:meth:`FirstContactSolver._capsule_bounds`),
    ``n . e_i(s + t) <= n . e_i + (n . de_i/ds) t + A_i t^2 / 2``, and the step ends where this
    lower bound reaches ``gap_tol / 2``. Near a face contact it is a Newton step with a certified
    second-order correction, so the advancement converges quadratically instead of
    geometrically (ratio ``1 - u/V``).

* broad phase: a link whose whole sweep over ``[0, s_max]`` (its bounding sphere at the middle
  fold, grown by ``V_j s_max / 2``) misses every part's bounding sphere is never measured.

Every step is a proof that the interval is clear, so no thin plate or corner can be skipped;
the search never evaluates a configuration past the contact, so no bracketing or bisection is
needed for correctness.

Modes: ``any_link`` accepts whichever link touches first; ``tip_first`` (the study's rule)
accepts only the distal link touching first, and reports ``proximal_first`` (with the link)
otherwise. A finger already overlapping the object at ``s = 0`` deeper than ``gap_tol`` is
``in_collision_at_open`` for that finger only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.contacts.contact_query import DEFAULT_MARGIN, ContactScene
from handgrasp_ros.contacts.hand_geometry import HandGeometry, Quat, Vec, quat_axis_angle, quat_mul, quat_rotate
from handgrasp_ros.exceptions import ContactError
from handgrasp_ros.objects.body import GraspObject

MODES = ("any_link", "tip_first")

#: Statuses of a finger's result.
CONTACT = "contact"
PROXIMAL_FIRST = "proximal_first"
NO_CONTACT = "no_contact"
IN_COLLISION_AT_OPEN = "in_collision_at_open"

#: A link this close to the object (m) touches it.
GAP_TOL = 1e-5

#: Default :attr:`FirstContactSolver.slab_below`, m.
SLAB_BELOW = math.inf


@dataclass(frozen=True)
class FingerContactResult:
    """Where one finger first touches the object.

    Attributes:
        finger: finger name.
        status: ``contact``, ``proximal_first`` (tip_first mode: a proximal link touched
            first; the finger still stops there), ``no_contact`` or ``in_collision_at_open``.
        s_contact: fold at first contact (None for ``no_contact`` / ``in_collision_at_open``).
        angles: the finger's joint angles at ``s_contact`` (rad, MCP first; at ``s_max`` when
            it never touches, at 0 when in collision at open).
        contacts: the finger's contacts there (palm frame).
        first_link: the link that touched (or overlaps) first, else None.
        evaluations: fcl distance evaluations spent.
        message: a human-readable explanation.
    """

    finger: str
    status: str
    s_contact: float | None
    angles: np.ndarray
    contacts: tuple[Contact, ...] = ()
    first_link: str | None = None
    evaluations: int = 0
    message: str = ""

    @property
    def accepted(self) -> bool:
        """True when the finger touches and the mode accepts it."""
        return self.status == CONTACT

    @property
    def s_stop(self) -> float | None:
        """The fold where the finger physically stops (None: it never touches)."""
        if self.status == IN_COLLISION_AT_OPEN:
            return 0.0
        return self.s_contact


@dataclass(frozen=True)
class HandClosure:
    """All fingers closed on one object.

    Attributes:
        results: finger -> its :class:`FingerContactResult` (finger order).
        palm_contacts: contacts of the palm with the object (the palm does not move).
        mode: ``any_link`` or ``tip_first``.
        s_max: the largest fold searched.
    """

    results: dict[str, FingerContactResult]
    palm_contacts: tuple[Contact, ...]
    mode: str
    s_max: float
    _kin: object = field(repr=False, compare=False, default=None)

    def folds(self, s: float | Mapping[str, float]) -> dict[str, float]:
        """Stopped fold per finger for a commanded fold: ``s_i = min(s, s_contact_i)``.

        ``s`` is one fold or a fold per finger. A finger in collision at open stays at 0.
        """
        out = {}
        for f, r in self.results.items():
            cmd = float(s[f]) if isinstance(s, Mapping) else float(s)
            stop = r.s_stop
            out[f] = cmd if stop is None else min(cmd, stop)
        return out

    def joint_angles(self, s: float | Mapping[str, float]) -> np.ndarray:
        """Joint angles (rad, suite order) of the hand stopped on the object at commanded fold s."""
        return self._kin.angles_from_folds(self.folds(s))  # type: ignore[union-attr]

    @property
    def contacts(self) -> list[Contact]:
        """Contacts of the accepted fingers and the palm, at full closure."""
        out = list(self.palm_contacts)
        for r in self.results.values():
            if r.accepted:
                out += r.contacts
        return out

    @property
    def all_contacts(self) -> list[Contact]:
        """Every contact found, including rejected (``proximal_first``) and overlapping fingers."""
        out = list(self.palm_contacts)
        for r in self.results.values():
            out += r.contacts
        return out

    def contacts_at(self, s: float | Mapping[str, float]) -> list[Contact]:
        """Contacts present at commanded fold s: the palm's and those of accepted fingers
        whose commanded fold has reached their contact fold."""
        out = list(self.palm_contacts)
        for f, r in self.results.items():
            cmd = float(s[f]) if isinstance(s, Mapping) else float(s)
            if r.accepted and r.s_contact is not None and cmd >= r.s_contact:
                out += r.contacts
        return out


@dataclass
class _Finger:
    name: str
    links: tuple[str, ...]
    joints: list  # JointInfo, MCP first
    ratios: np.ndarray
    base_p: Vec
    base_q: Quat
    speed: np.ndarray  # V_j, m per unit fold
    chain: list = field(default_factory=list)  # per joint (origin p, fixed q or None, axis, dtheta/ds)
    capsules: list = field(default_factory=list)  # per link (radius, axis ends (link frame), A per end) or None


class FirstContactSolver:
    """First contacts of a hand's fingers with objects; caches the fcl scene per object.

    Args:
        kin: the hand's :class:`~handgrasp_ros.kinematics.HandKinematics` (config, cam, URDF).
        hand: its collision geometry (default: parsed from ``kin.urdf``).
        gap_tol: a link this close (m) touches.
        margin: contacts are reported for links this close (m) at the contact fold.
        use_coal: coal GJK/EPA for convex object parts (else python-fcl BVH everywhere).
        newton: also take the certified second-order (Newton-like) step from the witness
            direction (see the module docstring); False: Lipschitz steps only.
        broad_phase: skip links whose whole sweep cannot reach the object's bounding spheres.
    """

    def __init__(self, kin, hand: HandGeometry | None = None, gap_tol: float = GAP_TOL,
                 margin: float = DEFAULT_MARGIN, *, use_coal: bool = True, newton: bool = True,
                 broad_phase: bool = True) -> None:
        self.kin = kin
        self.use_coal = bool(use_coal)
        self.newton = bool(newton)
        self.broad_phase = bool(broad_phase)
        #: second-order steps are tried when a link is closer than this (m); farther, the
        #: Lipschitz step is about as long and cheaper
        self.slab_below = SLAB_BELOW
        self.hand = hand if hand is not None else HandGeometry.from_kinematics(kin)
        self.gap_tol = float(gap_tol)
        self.margin = max(float(margin), self.gap_tol)
        self.finger_of_link = {l: kin.finger_of_link(l) for l in self.hand.shapes}
        self.fingers: dict[str, _Finger] = {}
        for fc in kin.config.fingers:
            joints = [self.hand.joints[l] for l in fc.link_names]
            base_p, base_q = self.hand.link_pose(joints[0].parent, {})
            ratios = np.asarray(kin.cable.joint_per_fold(fc.name), dtype=float)
            lengths = [math.sqrt(sum(c * c for c in j.p)) for j in joints[1:]]
            speed = []
            for jl in range(len(joints)):
                v = 0.0
                for k in range(jl + 1):
                    v += abs(ratios[k]) * (sum(lengths[k:jl]) + self.hand.reach(fc.link_names[jl]))
                speed.append(v)
            chain = [(j.p, None if j.q == (1.0, 0.0, 0.0, 0.0) else j.q, j.axis, float(r))
                     for j, r in zip(joints, ratios)]
            self.fingers[fc.name] = _Finger(fc.name, tuple(fc.link_names), joints, ratios, base_p, base_q,
                                            np.asarray(speed), chain, self._capsule_bounds(fc.link_names, joints, ratios, lengths))
        self._scene: ContactScene | None = None
        self._scene_key: tuple | None = None
        self._scene_obj: GraspObject | None = None

    def _capsule_bounds(self, links, joints, ratios, lengths) -> list:
        """Per link made of one capsule (and a revolute chain): its radius, its axis ends in the
        link frame, and per end ``A = sum_k |r_k| (2 S_k L_k + sum_{m >= k} |r_m| L_m)``, a bound of
        the end's acceleration per unit fold^2 (``r_k = dtheta_k/ds``, ``S_k = sum_{m < k} |r_m|``,
        ``L_k`` the chain length from joint ``k`` to the end). From ``de/ds = sum_k r_k w_k x (e - o_k)``:
        ``|dw_k/ds| <= S_k`` and ``|d(e - o_k)/ds| <= S_k L_k + sum_{m >= k} |r_m| L_m``."""
        out = []
        a = [abs(float(r)) for r in ratios]
        revolute = all(j.kind in ("revolute", "continuous") for j in joints)
        for jl, link in enumerate(links):
            shapes = self.hand.shapes.get(link, [])
            if not revolute or len(shapes) != 1 or shapes[0].kind != "capsule":
                out.append(None)
                continue
            sh = shapes[0]
            ends, accel = [], []
            for sign in (-1.0, 1.0):
                ax = quat_rotate(sh.q, (0.0, 0.0, sign * sh.half_length))
                e = (sh.p[0] + ax[0], sh.p[1] + ax[1], sh.p[2] + ax[2])
                le = math.sqrt(sum(c * c for c in e))
                L = [sum(lengths[k:jl]) + le for k in range(jl + 1)]
                A = 0.0
                for k in range(jl + 1):
                    S = sum(a[:k])
                    A += a[k] * (2.0 * S * L[k] + sum(a[m] * L[m] for m in range(k, jl + 1)))
                ends.append(e)
                accel.append(A)
            out.append((sh.radius, tuple(ends), tuple(accel)))
        return out

    # ---------------------------------------------------------------- scene cache
    def scene(self, obj: GraspObject) -> ContactScene:
        """The fcl scene of ``obj`` (reused while the object's geometry is the same; the pose is updated)."""
        key = tuple(id(p) for p in obj.collision_parts)
        if self._scene is None or key != self._scene_key:
            self._scene = ContactScene(self.hand, obj, self.finger_of_link, use_coal=self.use_coal)
            self._scene_key = key
            self._scene_obj = obj  # keep the meshes alive so their ids stay unique
        elif not np.array_equal(self._scene.pose, obj.pose):
            self._scene.set_object_pose(obj.pose)
        return self._scene

    # ---------------------------------------------------------------- kinematics
    @staticmethod
    def _chain(f: _Finger, s: float, upto: int) -> list[tuple[Vec, Quat]]:
        """Poses palm <- link of the finger's links 0..upto at fold s (the joint frames)."""
        p, q = f.base_p, f.base_q
        out = []
        for k in range(upto + 1):
            jp, jq, ax, r = f.chain[k]
            o = quat_rotate(q, jp)
            p = (p[0] + o[0], p[1] + o[1], p[2] + o[2])
            if jq is not None:
                q = quat_mul(q, jq)
            q = quat_mul(q, quat_axis_angle(ax, r * s))
            out.append((p, q))
        return out

    def _place_finger(self, scene: ContactScene, f: _Finger, s: float) -> None:
        for link, (p, q) in zip(f.links, self._chain(f, s, len(f.links) - 1)):
            scene.place_link(link, p, q)

    def _place_link_speed(self, scene: ContactScene, f: _Finger, s: float, upto: int) -> list[tuple[Vec, Quat]]:
        poses = self._chain(f, s, upto)
        scene.place_link(f.links[upto], *poses[upto])
        return poses

    def _sweep_misses(self, scene: ContactScene, f: _Finger, j: int, s0: float, s1: float) -> bool:
        """True when link ``j`` certainly stays clear of every object part over folds [s0, s1]:
        each of its points stays within ``V_j (s1 - s0) / 2`` of where it is at the middle fold,
        so the link's bounding sphere there, grown by that, bounds the whole sweep."""
        lo = scene.links.get(f.links[j])
        if lo is None:
            return True
        p, q = self._chain(f, 0.5 * (s0 + s1), j)[j]
        c = quat_rotate(q, lo.centre)
        cx, cy, cz = p[0] + c[0], p[1] + c[1], p[2] + c[2]
        grow = lo.radius + f.speed[j] * 0.5 * (s1 - s0)
        for part in scene.parts:
            if math.sqrt((cx - part.cx) ** 2 + (cy - part.cy) ** 2 + (cz - part.cz) ** 2) - grow - part.radius <= 0.0:
                return False
        return True

    def _slab_step(self, scene: ContactScene, f: _Finger, j: int, poses, wl, wo, lev: float) -> float:
        """A certified clear step (fold) from the current configuration, from the witness
        direction (0 when it does not apply). See the module docstring: with ``n`` the unit
        direction link -> object, the object lies in ``n . x >= c`` and the capsule of link
        ``j`` (axis ends ``e_i``, radius ``r``) in ``n . x <= max_i n . e_i + r``, so
        ``d >= c - r - max_i n . e_i(s)``; each ``n . e_i(s0 + t) <= n . e_i + (n . de_i/ds) t +
        A_i t^2 / 2`` with ``A_i`` a bound of ``|d^2 e_i / ds^2|``; the first ``t`` where this
        lower bound falls to ``lev`` ends the step."""
        cap = f.capsules[j]
        if cap is None or wl is None or wo is None:
            return 0.0
        nx, ny, nz = wo[0] - wl[0], wo[1] - wl[1], wo[2] - wl[2]
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn <= 0.0:
            return 0.0
        nx, ny, nz = nx / nn, ny / nn, nz / nn
        if scene.single_convex:
            # one convex part and coal's exact witness: the part's support plane passes through wo
            c = nx * wo[0] + ny * wo[1] + nz * wo[2]
        else:
            c = scene.support_min((nx, ny, nz))
        radius, ends, accel = cap
        p, q = poses[j]
        # joint rates: w_k (palm frame axis) and origin o_k
        rates = []
        for k in range(j + 1):
            o, qk = poses[k]
            rates.append((f.chain[k][3], quat_rotate(qk, f.chain[k][2]), o))
        step = math.inf
        for e_local, A in zip(ends, accel):
            d = quat_rotate(q, e_local)
            ex, ey, ez = p[0] + d[0], p[1] + d[1], p[2] + d[2]
            vx = vy = vz = 0.0
            for r, w, o in rates:
                dx, dy, dz = ex - o[0], ey - o[1], ez - o[2]
                vx += r * (w[1] * dz - w[2] * dy)
                vy += r * (w[2] * dx - w[0] * dz)
                vz += r * (w[0] * dy - w[1] * dx)
            m = c - radius - (nx * ex + ny * ey + nz * ez) - lev  # margin of this end's bound
            if m <= 0.0:
                return 0.0
            b = nx * vx + ny * vy + nz * vz
            # smallest t > 0 with A t^2 / 2 + b t = m
            t = (m / b if b > 0.0 else math.inf) if A <= 0.0 else (-b + math.sqrt(b * b + 2.0 * A * m)) / A
            step = min(step, t)
        return step

    # ---------------------------------------------------------------- search
    def first_contact(self, obj: GraspObject, finger: str, s_max: float = 1.0, mode: str = "any_link") -> FingerContactResult:
        """The first contact of one finger with ``obj`` over folds ``[0, s_max]``."""
        if mode not in MODES:
            raise ContactError(f"unknown first-contact mode {mode!r} (one of {', '.join(MODES)})")
        if finger not in self.fingers:
            raise ContactError(f"unknown finger {finger!r} (known: {', '.join(self.fingers)})")
        if not (math.isfinite(s_max) and s_max >= 0.0):
            raise ContactError(f"s_max must be a finite fold >= 0, got {s_max}")
        scene = self.scene(obj)
        return self._search(scene, self.fingers[finger], float(s_max), mode)

    def _search(self, scene: ContactScene, f: _Finger, s_max: float, mode: str) -> FingerContactResult:
        tol = self.gap_tol
        lev = 0.5 * tol  # certificates are at this level: d > lev on [0, horizon)
        n = len(f.links)
        V = [float(v) for v in f.speed]
        evals = 0
        inf = math.inf
        slab = self.newton
        horizon = [0.0] * n  # link j is certified clear of the object (d > lev) on [0, horizon[j])
        # s = 0: broad phase over the whole sweep, then overlap or touch?
        poses = self._chain(f, 0.0, n - 1)
        for link, (p, q) in zip(f.links, poses):
            scene.place_link(link, p, q)
        for j, link in enumerate(f.links):
            if self.broad_phase and self._sweep_misses(scene, f, j, 0.0, s_max):
                horizon[j] = inf
                continue
            d, wl, wo = scene.link_distance_witness(link, witness=slab)
            evals += 1
            if d <= tol:
                contacts = scene.link_contacts(link, self.margin)
                depth = max((c.depth for c in contacts), default=0.0)
                if d <= 0.0 and depth > tol:
                    return FingerContactResult(
                        f.name, IN_COLLISION_AT_OPEN, None, np.zeros(n), tuple(contacts), link, evals,
                        f"{f.name}: {link} already overlaps the object by {depth:.3g} m at s = 0 (open hand)",
                    )
                return self._result(scene, f, 0.0, j, mode, evals)
            step = (d - lev) / V[j]
            if slab and d < self.slab_below:
                step = max(step, self._slab_step(scene, f, j, poses[: j + 1], wl, wo, lev))
            horizon[j] = step
        # conservative advancement, per-link horizons (Lipschitz and second-order certificates)
        guard = 0
        while True:
            j = min(range(n), key=horizon.__getitem__)
            s = horizon[j]
            if s >= s_max:
                self._place_finger(scene, f, s_max)
                return FingerContactResult(f.name, NO_CONTACT, None, f.ratios * s_max, (), None, evals,
                                           f"{f.name}: no contact up to s = {s_max:g}")
            ps = self._place_link_speed(scene, f, s, j)
            d, wl, wo = scene.link_distance_witness(f.links[j], witness=slab)
            evals += 1
            if d <= tol:
                return self._result(scene, f, s, j, mode, evals)
            step = (d - lev) / V[j]
            if slab and d < self.slab_below:
                step = max(step, self._slab_step(scene, f, j, ps, wl, wo, lev))
            horizon[j] = s + step
            guard += 1
            if guard > 1_000_000:  # cannot happen: every step is >= (gap_tol - lev) / V
                raise ContactError(f"{f.name}: first-contact search did not converge")

    def _result(self, scene: ContactScene, f: _Finger, s: float, j: int, mode: str, evals: int) -> FingerContactResult:
        self._place_finger(scene, f, s)
        contacts = scene.contacts(f.links, self.margin)
        link = f.links[j]
        status = CONTACT
        msg = f"{f.name}: {link} touches at s = {s:.6f}"
        if mode == "tip_first" and j != len(f.links) - 1:
            status = PROXIMAL_FIRST
            msg = f"{f.name}: {link} touches before the fingertip link at s = {s:.6f} (tip_first rejects it)"
        return FingerContactResult(f.name, status, s, f.ratios * s, tuple(contacts), link, evals, msg)

    def close_hand(self, obj: GraspObject, s_max: float = 1.0, mode: str = "any_link") -> HandClosure:
        """First contacts of every finger, and the palm's contacts, with ``obj``."""
        results = {f: self.first_contact(obj, f, s_max, mode) for f in self.fingers}
        scene = self.scene(obj)
        palm = self.hand.root
        palm_contacts = tuple(scene.link_contacts(palm, self.margin)) if palm in scene.links else ()
        return HandClosure(results, palm_contacts, mode, float(s_max), self.kin)


_SOLVERS: dict[int, tuple[object, FirstContactSolver]] = {}


def solver_for(kin) -> FirstContactSolver:
    """A cached :class:`FirstContactSolver` per kinematics object."""
    entry = _SOLVERS.get(id(kin))
    if entry is None or entry[0] is not kin:
        entry = (kin, FirstContactSolver(kin))
        _SOLVERS[id(kin)] = entry
    return entry[1]


def first_contact(kin, obj: GraspObject, finger: str, s_max: float = 1.0, mode: str = "any_link") -> FingerContactResult:
    """The first contact of one finger of the hand ``kin`` with ``obj`` (see the module docstring)."""
    return solver_for(kin).first_contact(obj, finger, s_max, mode)


def close_hand(kin, obj: GraspObject, s_max: float = 1.0, mode: str = "any_link") -> HandClosure:
    """Close every finger of ``kin`` on ``obj`` until first contact; see :class:`HandClosure`."""
    return solver_for(kin).close_hand(obj, s_max, mode)
