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
* each link keeps such a certified horizon ``h_j``; the finger is collision free on
  ``[0, min_j h_j]``; the link with the smallest horizon is re-measured there, until a link
  is within ``gap_tol`` (contact) or every horizon passes ``s_max`` (no contact).

The advancement converges geometrically onto the contact from below and stops when a link is
within ``gap_tol``; it never evaluates a configuration past the contact, so no bracketing or
bisection is needed for correctness (a bracket + bisection refinement to cut evaluations is
future work).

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


class FirstContactSolver:
    """First contacts of a hand's fingers with objects; caches the fcl scene per object.

    Args:
        kin: the hand's :class:`~handgrasp_ros.kinematics.HandKinematics` (config, cam, URDF).
        hand: its collision geometry (default: parsed from ``kin.urdf``).
        gap_tol: a link this close (m) touches.
        margin: contacts are reported for links this close (m) at the contact fold.
    """

    def __init__(self, kin, hand: HandGeometry | None = None, gap_tol: float = GAP_TOL,
                 margin: float = DEFAULT_MARGIN) -> None:
        self.kin = kin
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
            self.fingers[fc.name] = _Finger(fc.name, tuple(fc.link_names), joints, ratios, base_p, base_q,
                                            np.asarray(speed))
        self._scene: ContactScene | None = None
        self._scene_key: tuple | None = None
        self._scene_obj: GraspObject | None = None

    # ---------------------------------------------------------------- scene cache
    def scene(self, obj: GraspObject) -> ContactScene:
        """The fcl scene of ``obj`` (reused while the object's geometry is the same; the pose is updated)."""
        key = tuple(id(p) for p in obj.collision_parts)
        if self._scene is None or key != self._scene_key:
            self._scene = ContactScene(self.hand, obj, self.finger_of_link)
            self._scene_key = key
            self._scene_obj = obj  # keep the meshes alive so their ids stay unique
        elif not np.array_equal(self._scene.pose, obj.pose):
            self._scene.set_object_pose(obj.pose)
        return self._scene

    # ---------------------------------------------------------------- kinematics
    def _place_finger(self, scene: ContactScene, f: _Finger, s: float) -> None:
        p, q = f.base_p, f.base_q
        for k, (j, link) in enumerate(zip(f.joints, f.links)):
            o = quat_rotate(q, j.p)
            p = (p[0] + o[0], p[1] + o[1], p[2] + o[2])
            q = quat_mul(quat_mul(q, j.q), quat_axis_angle(j.axis, f.ratios[k] * s))
            scene.place_link(link, p, q)

    def _place_link_speed(self, scene: ContactScene, f: _Finger, s: float, upto: int) -> None:
        p, q = f.base_p, f.base_q
        for k in range(upto + 1):
            j = f.joints[k]
            o = quat_rotate(q, j.p)
            p = (p[0] + o[0], p[1] + o[1], p[2] + o[2])
            q = quat_mul(quat_mul(q, j.q), quat_axis_angle(j.axis, f.ratios[k] * s))
        scene.place_link(f.links[upto], p, q)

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
        n = len(f.links)
        evals = 0
        # s = 0: overlap or touch?
        self._place_finger(scene, f, 0.0)
        horizon = np.empty(n)
        for j, link in enumerate(f.links):
            d = scene.link_distance(link)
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
            horizon[j] = d / f.speed[j]
        # conservative advancement, per-link horizons
        guard = 0
        while True:
            j = int(np.argmin(horizon))
            s = float(horizon[j])
            if s >= s_max:
                self._place_finger(scene, f, s_max)
                return FingerContactResult(f.name, NO_CONTACT, None, f.ratios * s_max, (), None, evals,
                                           f"{f.name}: no contact up to s = {s_max:g}")
            self._place_link_speed(scene, f, s, j)
            d = scene.link_distance(f.links[j])
            evals += 1
            if d <= tol:
                return self._result(scene, f, s, j, mode, evals)
            horizon[j] = s + d / f.speed[j]
            guard += 1
            if guard > 1_000_000:  # cannot happen: every step is >= gap_tol / V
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
