"""A tendon finger closing on an object: the links beyond the first that touches keep curling.

With the tendon model (:mod:`handgrasp_ros.hand.tendon`) the wearer's wrist pulls the finger's
tendon an excursion ``x`` from 0 to its ``cable_excursion``. Each joint whose distal links touch
nothing balances its own torque, ``theta_j = (r_j / k_j) T``; the excursion is ``x = sum_j r_j
theta_j``. Here a link that touches the object **stops** (its joint and every joint proximal to it
keep their angles), and so does a joint that reaches its upper limit; the other joints share the
rest of the excursion:

    T = (x - x_stopped) / sum_{j free} r_j^2 / k_j,      theta_j = (r_j / k_j) T  (j free).

Between two events the free joints move along a straight line in joint space, linear in ``x``.
Until the first link touches, every joint is free and the path is the cam's, so the first event
is the coupled finger's certified first contact (:mod:`handgrasp_ros.contacts.search`). After it,
the search advances ``x`` in steps that are each a proof that no moving link can touch before the
step's end (conservative advancement, as the coupled finger's first contact,
:mod:`handgrasp_ros.contacts.sweep`): with ``d_i`` the distance of moving link ``i`` and
``V_i = sum_{j <= i, j free} |dtheta_j/dx| L_ji`` a bound of its points' speed per metre of
excursion (``L_ji``: :func:`~handgrasp_ros.contacts.sweep.lever_arms`, the coupled finger's
bound: joint-to-joint distances plus the link's reach), it cannot touch
before ``x + (d_i - tol / 2) / V_i``. A link within ``tol`` (:data:`~handgrasp_ros.contacts.closure.GAP_TOL`,
the coupled finger's tolerance) touches. Until every link touches, a stop at the last excursion
reached is reported; the finger has then wrapped the object as far as the tendon could pull it.
Palm frame, SI units; core (no rclpy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handgrasp_ros.contacts.closure import GAP_TOL, IN_COLLISION_AT_OPEN
from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.contacts.sweep import lever_arms
from handgrasp_ros.objects.body import GraspObject

#: Most advancement steps of one finger's closing (a bound, never reached on the suite's objects).
MAX_STEPS: int = 20000


@dataclass(frozen=True)
class WrapEvent:
    """One event of a closing: at excursion ``excursion_m`` (tension ``tension_N``) ``what``
    (``touches`` or ``at_limit``) happened to ``name`` (a link or a joint)."""

    excursion_m: float
    tension_N: float
    what: str
    name: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "excursion_m", float(self.excursion_m))
        object.__setattr__(self, "tension_N", float(self.tension_N))


@dataclass(frozen=True)
class WrapStage:
    """From ``excursion_m`` on (to the next stage) the joints not ``free`` keep ``angles``; the
    free ones share the rest of the excursion, ``theta_j = (r_j / k_j) T``."""

    excursion_m: float
    angles: np.ndarray
    free: np.ndarray


@dataclass(frozen=True)
class WrapResult:
    """How one tendon finger closed on the object.

    Attributes:
        finger: its name.
        angles: its joint angles at the end, rad (MCP first).
        excursion_m: the tendon excursion reached (its ``cable_excursion`` unless every link
            stopped first), m.
        tension_N: the tendon tension at the end of the free joints' motion, N (the last free
            joints' return torque; once every joint has stopped it is the wearer's pull).
        events: the closing sequence, in order.
        touching: the links that touch the object, proximal first.
        contacts: the contacts, at the end, of the links within ``tol`` of the object
            (:data:`~handgrasp_ros.contacts.closure.GAP_TOL`, the coupled finger's touching tolerance).
        steps: advancement steps taken.
        stages: the closing as a path in excursion: one :class:`WrapStage` from 0 and one after
            each event (:meth:`angles_at` and :meth:`contacts_at` read it at any excursion).
        full_excursion_m: the finger's ``cable_excursion`` (its excursion at fold 1), m.
    """

    finger: str
    angles: np.ndarray
    excursion_m: float
    tension_N: float
    events: tuple[WrapEvent, ...]
    touching: tuple[str, ...]
    contacts: tuple[Contact, ...]
    steps: int
    stages: tuple[WrapStage, ...] = ()
    full_excursion_m: float = 0.0

    @property
    def touched_at(self) -> dict[str, float]:
        """Per link that touched, the excursion at which it touched, m."""
        return {e.name: e.excursion_m for e in self.events if e.what == "touches"}

    @property
    def last_touch_fold(self) -> float | None:
        """The fold (excursion over :attr:`full_excursion_m`) at which the last link touched: what
        the wrist must command for every contact of the closing (None: nothing touched)."""
        touches = self.touched_at
        return max(touches.values()) / self.full_excursion_m if touches and self.full_excursion_m > 0 else None

    def angles_at(self, excursion_m: float, tendon) -> np.ndarray:
        """The finger's joint angles when the wrist has pulled ``excursion_m`` (m, at most
        :attr:`excursion_m`) of ``tendon`` (its :class:`~handgrasp_ros.hand.tendon.TendonModel`):
        piecewise linear in the excursion between events, the cam before the first."""
        x = min(float(excursion_m), self.excursion_m)
        stage = next(st for st in reversed(self.stages) if st.excursion_m <= x + 1e-15)
        th, free = stage.angles.copy(), stage.free
        if free.any():
            r, c = tendon.r, tendon.compliance
            th[free] = c[free] * max(x - float(r[~free] @ th[~free]), 0.0) / float(r[free] @ c[free])
        return th

    def contacts_at(self, excursion_m: float) -> list[Contact]:
        """The contacts present at excursion ``excursion_m`` (m): those of the links that touched
        by then (a link that touches stops, with every joint proximal to it)."""
        since = self.touched_at
        return [c for c in self.contacts if since.get(c.link, np.inf) <= float(excursion_m) + 1e-15]


def wrap_finger(kin, obj: GraspObject, finger: str, tol: float = GAP_TOL, fold: float = 1.0,
                first=None) -> WrapResult:
    """Close ``finger`` of ``kin``'s hand on ``obj`` with its tendon (module doc), up to the
    excursion ``fold`` x its ``cable_excursion`` (the wearer's wrist at that fold). ``first``: the
    finger's first contact when already searched (a :class:`HandClosure` result for ``obj``)."""
    from handgrasp_ros.contacts.search import solver_for

    cfg = kin.config.finger(finger)
    tendon = cfg.tendon
    r, c = tendon.r, tendon.compliance
    n = cfg.n_joints
    links, joints = cfg.link_names, cfg.joint_names
    hi = np.array([h for _, h in cfg.joint_limits])
    theta = np.zeros(n)
    free = np.ones(n, dtype=bool)  # joints still moving
    touching: list[str] = []
    events: list[WrapEvent] = []
    stages = [WrapStage(0.0, theta.copy(), free.copy())]
    x_full = float(fold) * float(cfg.cable_excursion)

    # Until the first link touches every joint is free: the tendon's free closing is the cam
    # (checked when the hand is loaded), so the first event is the coupled finger's certified
    # first contact, s = x / x_full (the compiled search). A finger that touches nothing up to
    # the fold is the coupled finger's free closing: no further search.
    if first is None:
        first = solver_for(kin).first_contact(obj, finger)
    if first.status == "no_contact" or (first.s_contact is not None and first.s_contact >= fold):
        T = x_full / float(r @ c)
        return WrapResult(finger, c * T, x_full, T, (), (), (), first.evaluations, tuple(stages),
                          float(cfg.cable_excursion))
    scene = solver_for(kin).scene(obj)
    hand = scene.hand
    lever = np.asarray(lever_arms(hand, links))  # lever[k, i]: joint k to any point of link i

    def place(th: np.ndarray, start: int = 0) -> None:
        """Place links ``start..`` (those proximal to the first joint that moved keep their pose)."""
        angles = dict(zip(joints, (float(v) for v in th)))
        for link in links[start:]:
            scene.place_link(link, *hand.link_pose(link, angles))

    def state(x: float) -> tuple[np.ndarray, float]:
        """Angles and tension at excursion ``x`` with the current free set."""
        x_stop = float(r[~free] @ theta[~free])
        S = float(r[free] @ c[free])
        T = (x - x_stop) / S
        th = theta.copy()
        th[free] = c[free] * T
        return th, T

    def stop_through(i: int, x: float, T: float, th: np.ndarray) -> None:
        """Link ``i`` touches: joints 0..i keep their angles."""
        theta[:] = th
        free[: i + 1] = False
        touching.append(links[i])
        events.append(WrapEvent(x, T, "touches", links[i]))
        stages.append(WrapStage(float(x), theta.copy(), free.copy()))

    def touches_within_tol(upto: int, x: float, T: float) -> None:
        """Links ``0..upto-1`` not yet touching that are within ``tol`` now touch, at ``x``."""
        for j in range(upto):
            if links[j] not in touching and scene.link_distance(links[j]) <= tol:
                touching.append(links[j])
                events.append(WrapEvent(x, T, "touches", links[j]))

    x, steps = 0.0, first.evaluations
    if first.first_link is not None:
        x = 0.0 if first.s_contact is None else float(first.s_contact) * float(cfg.cable_excursion)
        th, T = state(x)
        i = links.index(first.first_link)
        stop_through(i, x, T, th)
        place(th)
        touches_within_tol(i, x, T)  # a link proximal to it that touches at the same pull
    th, T = state(x) if free.any() else (theta.copy(), 0.0)
    place(th)
    while free.any() and x < x_full and steps < MAX_STEPS:
        steps += 1
        th, T = state(x)
        rate = np.where(free, c / float(r[free] @ c[free]), 0.0)  # dtheta/dx
        # the excursion at which the next free joint reaches its upper limit
        to_limit = np.where(free & (rate > 0), (hi - th) / np.maximum(rate, 1e-300), np.inf)
        j_lim = int(np.argmin(to_limit))
        dx_max = min(x_full - x, float(to_limit[j_lim]))
        first_moving = int(np.argmax(free))
        dx = dx_max
        hit = -1
        for i in range(first_moving, n):
            d = scene.link_distance(links[i])
            if d <= tol:
                hit = i
                break
            V = float(rate[: i + 1] @ lever[: i + 1, i])  # rate is 0 on the stopped joints
            if V > 0:
                dx = min(dx, (d - 0.5 * tol) / V)
        if hit >= 0:
            stop_through(hit, x, T, th)
            continue
        x = x + dx
        th, T = state(x)
        if dx == dx_max and dx_max == float(to_limit[j_lim]) and x < x_full:
            th[j_lim] = hi[j_lim]
            theta[:] = th
            free[j_lim] = False
            events.append(WrapEvent(x, T, "at_limit", joints[j_lim]))
            stages.append(WrapStage(float(x), theta.copy(), free.copy()))
        place(th, first_moving)
    th, T = state(x) if free.any() else (theta.copy(), T)
    place(th)
    touches_within_tol(n, x, T)  # a link the last step brought within the tolerance
    contacts = tuple(ct for link in touching for ct in scene.link_contacts(link, margin=tol))
    order = {l: k for k, l in enumerate(links)}
    return WrapResult(finger, th, float(x), float(T), tuple(events), tuple(sorted(touching, key=order.get)),
                      contacts, steps, tuple(stages), float(cfg.cable_excursion))


def wrapped_hand(kin, closure, wraps: dict[str, WrapResult],
                 folds: dict[str, float]) -> tuple[dict[str, np.ndarray], list[Contact]]:
    """The tendon hand at a commanded fold per finger (``folds``, the wrist's pull as a fraction of
    each finger's ``cable_excursion``): the joint angles of every finger that has touched by then
    (its wrapped ones, :meth:`WrapResult.angles_at`; a finger overlapping the object at the open
    hand stays open, as the coupled finger does), and every contact then (the palm's, from
    ``closure``, and the touching links'). A finger that has touched nothing is on the cam at its
    fold: the caller keeps its angles."""
    stopped: dict[str, np.ndarray] = {}
    contacts = list(closure.palm_contacts)
    for f in kin.config.fingers:
        if closure.results[f.name].status == IN_COLLISION_AT_OPEN:
            stopped[f.name] = np.zeros(f.n_joints)
            continue
        w = wraps[f.name]
        x = float(folds[f.name]) * float(f.cable_excursion)
        touches = w.touched_at
        if touches and x >= min(touches.values()) - 1e-15:
            stopped[f.name] = w.angles_at(x, f.tendon)
        contacts += w.contacts_at(x)
    return stopped, contacts


def wrap_hand(kin, obj: GraspObject, tol: float = GAP_TOL, fold: float = 1.0,
              closure=None) -> dict[str, WrapResult]:
    """Every finger of ``kin``'s hand closed on ``obj`` with its tendon, up to ``fold``; with
    ``closure`` (the hand's first contacts on ``obj``, searched up to at least ``fold``) the first
    contacts are not searched again."""
    first = closure.results if closure is not None else {}
    return {f: wrap_finger(kin, obj, f, tol, fold, first.get(f)) for f in kin.config.finger_names}


__all__ = ["WrapEvent", "WrapResult", "WrapStage", "wrap_finger", "wrap_hand", "wrapped_hand", "MAX_STEPS"]

