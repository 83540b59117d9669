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

* planar fingers (every joint turns about one axis, as in the suite's hands): the link frames
  of a fold come from one sin/cos per link with precomputed per-link vectors
  (:class:`_Planar`), in plain floats, and the coal transforms are updated in place; the
  second-order step then also uses a sharper, direction-aware acceleration bound
  (``|n_perp| sum_m cum_m^2 |x_m perp|``, see :meth:`FirstContactSolver._slab_step_planar`).
  Other fingers use the quaternion chain (:meth:`FirstContactSolver._chain`), which also
  stays the reference the tests check the fast path against.

* compiled: planar fingers of capsules against objects whose parts are all queried with coal
  (the suite's hands, every object but ``use_coal=False``) run this search in C
  (``contacts/_geometry.c``, built by setup.py; :attr:`FirstContactSolver.compiled`), with
  GJK lower bounds on convex parts' vertices and exact triangle distances on non-convex parts
  in place of coal's, and closed forms on analytic spheres, capsules and cylinders (segment-point
  and segment-segment distances, GJK on the cylinder's support function); the kernel also
  returns, at the stop, each (link, part) pair within the contact margin with the part's
  nearest point and the capsule's surface normal there (the contact normal at an edge or a
  vertex), so the contacts need only the face and feature lookup (coal still measures
  overlaps at the open hand). The Python search stays for the other cases, for an
  install without a C compiler, and as the reference the tests check the kernel against.

Every step is a proof that the interval is clear, so no thin plate or corner can be skipped;
the search never evaluates a configuration past the contact, so no bracketing or bisection is
needed for correctness.

Modes: ``any_link`` accepts whichever link touches first; ``tip_first`` (Hwang 2025's rule)
accepts only the distal link touching first, and reports ``proximal_first`` (with the link)
otherwise. A finger already overlapping the object at ``s = 0`` deeper than ``gap_tol`` is
``in_collision_at_open`` for that finger only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.contacts.contact_query import DEFAULT_MARGIN, ContactScene, _bounding_sphere
from handgrasp_ros.contacts.hand_geometry import HandGeometry
from handgrasp_ros.exceptions import ContactError
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.spatial import Quat, Vec, quat_axis_angle, quat_mul, quat_rotate

try:  # the search loop compiled (contacts/_geometry.c, built by setup.py)
    from handgrasp_ros.contacts import _geometry
except ImportError:  # installed without a C compiler: the same search runs in Python
    _geometry = None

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

#: Default :attr:`FirstContactSolver.hull_above`, m.
HULL_ABOVE = 3e-4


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
    planar: _Planar | None = None  # plain-float kinematics of a one-axis finger (None: quaternion chain)
    packed: np.ndarray | None = None  # the planar finger for the compiled search (None: not all capsules)

# ------------------------------------------------------------------------ planar fingers
def _mat9(q: Quat) -> tuple:
    w, x, y, z = q
    return (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))


def _mm9(A: tuple, B: tuple) -> tuple:
    return tuple(sum(A[3 * i + k] * B[3 * k + j] for k in range(3)) for i in range(3) for j in range(3))


def _mv9(A: tuple, v) -> Vec:
    return tuple(A[3 * i] * v[0] + A[3 * i + 1] * v[1] + A[3 * i + 2] * v[2] for i in range(3))  # type: ignore[return-value]


@dataclass
class _Planar:
    """A finger whose joints all turn about one axis ``a`` (joint frames without a fixed
    rotation after the first): link ``k`` has orientation ``B0 Rot_a(phi_k)``, ``phi_k =
    cum_k s``, and ``B0 Rot_a(phi) = c M1 + sn M2 + u M3`` (``c = cos phi``, ``sn = sin phi``,
    ``u = 1 - c``; ``M1 = B0``, ``M2 = B0 [a]x``, ``M3 = (B0 a) a^T``), so every point fixed in
    a link is ``o_k + c X1 + sn X2 + u X3`` with ``X_i = M_i x`` precomputed, and every joint
    axis is ``w = B0 a`` in the palm frame; a shape's quaternion is ``ch Q1 + sh Q2`` (``ch, sh``:
    cos and sin of ``phi / 2``). A fold's link frames then cost one sin/cos per link."""

    o0: Vec  # first joint origin, palm frame (fixed)
    cum: list  # per link: phi_k / s
    rates: list  # per joint: dtheta_k / ds
    w: Vec  # every joint axis, palm frame
    step: list  # per link k < n - 1: the next joint origin, as 9 floats (X1, X2, X3)
    shapes: list  # per link: per shape (origin as 9 floats, Q1, Q2: its quaternion is ch Q1 + sh Q2)
    centre: list  # per link: bounding-sphere centre, 9 floats
    ends: list  # per link: capsule axis ends, each 9 floats (None: not one capsule)
    accel: list  # per link: per end, sum_m cum_m^2 |x_m perp a| (see FirstContactSolver._slab_step_planar)


def _planar(hand: HandGeometry, joints, ratios, base_p: Vec, base_q: Quat, capsules) -> _Planar | None:
    if not joints or any(j.kind not in ("revolute", "continuous") for j in joints):
        return None
    a = joints[0].axis
    if any(max(abs(x - y) for x, y in zip(j.axis, a)) > 0.0 for j in joints) or \
            any(j.q != (1.0, 0.0, 0.0, 0.0) for j in joints[1:]):
        return None
    q0 = quat_mul(base_q, joints[0].q)
    o = quat_rotate(base_q, joints[0].p)
    o0 = (base_p[0] + o[0], base_p[1] + o[1], base_p[2] + o[2])
    M1 = _mat9(q0)
    K = (0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
    M2 = _mm9(M1, K)
    b = _mv9(M1, a)
    M3 = tuple(b[i] * a[j] for i in range(3) for j in range(3))
    Q1, Q2 = q0, quat_mul(q0, (0.0, a[0], a[1], a[2]))

    def pt(x) -> tuple:
        return (*_mv9(M1, x), *_mv9(M2, x), *_mv9(M3, x))

    cum, acc = [], 0.0
    for r in ratios:
        acc += float(r)
        cum.append(acc)
    step = [pt(j.p) for j in joints[1:]]
    shapes, centre, ends, accel = [], [], [], []

    def perp(x) -> float:  # |x| perpendicular to the joint axis a
        ax = x[0] * a[0] + x[1] * a[1] + x[2] * a[2]
        return math.sqrt(max(0.0, x[0] * x[0] + x[1] * x[1] + x[2] * x[2] - ax * ax))

    for k, j in enumerate(joints):
        sh = hand.shapes.get(j.child, [])
        per = []
        for s in sh:
            per.append((pt(s.p), quat_mul(Q1, s.q), quat_mul(Q2, s.q)))
        shapes.append(per)
        centre.append(pt(_bounding_sphere(sh)[0]) if sh else None)
        cap = capsules[k]
        ends.append(None if cap is None else [pt(e) for e in cap[1]])
        # per end: sum_m cum_m^2 |x_m perp a| over the lever vectors x_m (the next joint origins, then the end)
        if cap is None:
            accel.append(None)
        else:
            base = sum(cum[m] ** 2 * perp(joints[m + 1].p) for m in range(k))
            accel.append(tuple(base + cum[k] ** 2 * perp(e) for e in cap[1]))
    return _Planar(o0, cum, [float(r) for r in ratios], b, step, shapes, centre, ends, accel)


def _planar_origins(pl: _Planar, s: float, j: int) -> list:
    """Joint origins o_0..o_j (palm frame) at fold s."""
    ox, oy, oz = pl.o0
    out = [pl.o0]
    cum = pl.cum
    for k in range(j):
        sh = math.sin(0.5 * cum[k] * s)
        ch = math.cos(0.5 * cum[k] * s)
        sn = 2.0 * sh * ch
        u = 2.0 * sh * sh
        c = 1.0 - u
        X = pl.step[k]
        ox += c * X[0] + sn * X[3] + u * X[6]
        oy += c * X[1] + sn * X[4] + u * X[7]
        oz += c * X[2] + sn * X[5] + u * X[8]
        out.append((ox, oy, oz))
    return out


def _pack_planar(f: _Finger, link_radius: Sequence[float]) -> np.ndarray | None:
    """The planar finger as the compiled search's float64 buffer (layout: ``_geometry.c``);
    None unless every link is one capsule. ``link_radius``: the links' bounding-sphere radii."""
    pl = f.planar
    if pl is None or any(c is None for c in f.capsules):
        return None
    out = [float(len(f.links)), *pl.o0, *pl.w, *pl.cum, *pl.rates, *(float(v) for v in f.speed)]
    for X in pl.step:
        out += X
    for j, (radius, _ends, accel) in enumerate(f.capsules):
        out += [1.0, radius, *pl.ends[j][0], *pl.ends[j][1], *accel, *pl.accel[j], *pl.centre[j],
                float(link_radius[j])]
    return np.array(out, dtype=float)


class FirstContactSolver:
    """First contacts of a hand's fingers with objects; caches the fcl scene per object.

    Args:
        kin: the hand's :class:`~handgrasp_ros.kinematics.HandKinematics` (config, cam, URDF).
        hand: its collision geometry (default: parsed from ``kin.urdf``).
        gap_tol: a link this close (m) touches.
        margin: contacts are reported for links this close (m) at the contact fold.
        use_coal: coal for the object parts (GJK/EPA on convex ones, a BVH bounded by its convex
            hull on non-convex ones); False: python-fcl BVH everywhere.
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
        #: plain-float kinematics for fingers whose joints share one axis (False: quaternion chain)
        self.planar = True
        #: planar capsule fingers against convex parts search in compiled code (``_geometry``,
        #: same steps; False or no compiled module: in Python)
        self.compiled = _geometry is not None
        #: second-order steps are tried when a link is closer than this (m); farther, the
        #: Lipschitz step is about as long and cheaper
        self.slab_below = SLAB_BELOW
        #: a non-convex part counts with its convex hull's distance while that is at least
        #: this (m): a certified lower bound at a few us, instead of its BVH's ~35 us
        self.hull_above = HULL_ABOVE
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
            caps = self._capsule_bounds(fc.link_names, joints, ratios, lengths)
            f = _Finger(fc.name, tuple(fc.link_names), joints, ratios, base_p, base_q, np.asarray(speed), chain,
                        caps, _planar(self.hand, joints, ratios, base_p, base_q, caps))
            f.packed = _pack_planar(f, [_bounding_sphere(self.hand.shapes.get(l, []))[1] if l in self.hand.shapes
                                        else 0.0 for l in f.links])
            self.fingers[fc.name] = f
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

    # ---------------------------------------------------------------- planar fast path
    @staticmethod
    def _place_planar_link(scene: ContactScene, f: _Finger, s: float, j: int, o: Vec) -> tuple:
        """Place link ``j`` (joint origin ``o``) of a planar finger at fold s; returns
        ``(c, sn, u)`` of its angle (see :class:`_Planar`)."""
        pl = f.planar
        h = 0.5 * pl.cum[j] * s
        sh = math.sin(h)
        ch = math.cos(h)
        sn = 2.0 * sh * ch
        u = 2.0 * sh * sh
        c = 1.0 - u
        lo = scene.links.get(f.links[j])
        if lo is not None:
            ox, oy, oz = o
            for k, (S, Q1, Q2) in enumerate(pl.shapes[j]):
                ps = (ox + c * S[0] + sn * S[3] + u * S[6],
                      oy + c * S[1] + sn * S[4] + u * S[7],
                      oz + c * S[2] + sn * S[5] + u * S[8])
                qs = (ch * Q1[0] + sh * Q2[0], ch * Q1[1] + sh * Q2[1], ch * Q1[2] + sh * Q2[2], ch * Q1[3] + sh * Q2[3])
                scene.set_shape_pose(lo, k, ps, qs)
            Z = pl.centre[j]
            lo.world_centre = (ox + c * Z[0] + sn * Z[3] + u * Z[6],
                               oy + c * Z[1] + sn * Z[4] + u * Z[7],
                               oz + c * Z[2] + sn * Z[5] + u * Z[8])
        return c, sn, u

    @classmethod
    def _place_planar_at(cls, scene: ContactScene, f: _Finger, s: float, j: int) -> tuple:
        """:func:`_planar_origins` and :meth:`_place_planar_link` in one (the search's hot path):
        places link ``j`` at fold ``s``; returns the joint origins ``o_0..o_j`` and ``(c, sn, u)``."""
        os = _planar_origins(f.planar, s, j)
        return os, cls._place_planar_link(scene, f, s, j, os[-1])

    def _place_finger_planar(self, scene: ContactScene, f: _Finger, s: float) -> None:
        n = len(f.links)
        for j, o in enumerate(_planar_origins(f.planar, s, n - 1)):
            self._place_planar_link(scene, f, s, j, o)

    def _sweep_misses_planar(self, scene: ContactScene, f: _Finger, j: int, s0: float, s1: float) -> bool:
        """:meth:`_sweep_misses` with the planar kinematics."""
        lo = scene.links.get(f.links[j])
        if lo is None:
            return True
        pl = f.planar
        sm = 0.5 * (s0 + s1)
        ox, oy, oz = _planar_origins(pl, sm, j)[j]
        phi = pl.cum[j] * sm
        c, sn = math.cos(phi), math.sin(phi)
        u = 1.0 - c
        Z = pl.centre[j]
        cx = ox + c * Z[0] + sn * Z[3] + u * Z[6]
        cy = oy + c * Z[1] + sn * Z[4] + u * Z[7]
        cz = oz + c * Z[2] + sn * Z[5] + u * Z[8]
        grow = lo.radius + f.speed[j] * 0.5 * (s1 - s0)
        for part in scene.parts:
            if math.sqrt((cx - part.cx) ** 2 + (cy - part.cy) ** 2 + (cz - part.cz) ** 2) - grow - part.radius <= 0.0:
                return False
        return True

    def _slab_step_planar(self, scene: ContactScene, f: _Finger, j: int, os: list, trig: tuple, wl, wo,
                          lev: float) -> float:
        """:meth:`_slab_step` with the planar kinematics: every joint axis is ``w``, so an end's
        velocity is ``w x (cum_j e - sum_k r_k o_k)``; and its acceleration along ``n`` is
        ``-sum_m cum_m^2 n . (R_m x_m)_perp`` (``x_m``: the lever vectors of the chain to the end,
        ``perp``: normal to ``w``), at most ``|n_perp| sum_m cum_m^2 |x_m perp|``: a sharper ``A``
        than the direction-free bound of :meth:`_capsule_bounds` (the smaller is used)."""
        pl = f.planar
        E = pl.ends[j]
        if E is None or wl is None or wo is None:
            return 0.0
        wlx, wly, wlz = wl.tolist() if hasattr(wl, "tolist") else wl
        wox, woy, woz = wo.tolist() if hasattr(wo, "tolist") else wo
        nx, ny, nz = wox - wlx, woy - wly, woz - wlz
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn <= 0.0:
            return 0.0
        nx, ny, nz = nx / nn, ny / nn, nz / nn
        if scene.single_convex:
            cpl = nx * wox + ny * woy + nz * woz
        else:
            cpl = scene.support_min((nx, ny, nz))
        radius, _ends, accel = f.capsules[j]
        wx, wy, wz = pl.w
        nw = nx * wx + ny * wy + nz * wz
        perp = math.sqrt(max(0.0, 1.0 - nw * nw))
        c, sn, u = trig
        ox, oy, oz = os[j]
        cj = pl.cum[j]
        rx = ry = rz = 0.0
        for k in range(j + 1):
            r = pl.rates[k]
            o = os[k]
            rx += r * o[0]
            ry += r * o[1]
            rz += r * o[2]
        step = math.inf
        for X, A, Ap in zip(E, accel, pl.accel[j]):
            Ap *= perp
            if Ap < A:
                A = Ap
            ex = ox + c * X[0] + sn * X[3] + u * X[6]
            ey = oy + c * X[1] + sn * X[4] + u * X[7]
            ez = oz + c * X[2] + sn * X[5] + u * X[8]
            m = cpl - radius - (nx * ex + ny * ey + nz * ez) - lev  # margin of this end's bound
            if m <= 0.0:
                return 0.0
            dx, dy, dz = cj * ex - rx, cj * ey - ry, cj * ez - rz
            b = nx * (wy * dz - wz * dy) + ny * (wz * dx - wx * dz) + nz * (wx * dy - wy * dx)
            t = (m / b if b > 0.0 else math.inf) if A <= 0.0 else (-b + math.sqrt(b * b + 2.0 * A * m)) / A
            if t < step:
                step = t
        return step

    def _search_compiled(self, scene: ContactScene, f: _Finger, s_max: float, mode: str) -> FingerContactResult:
        """:meth:`_search_planar` in compiled code (``_geometry.search``: the same certified steps,
        with GJK lower bounds on convex parts' vertices and exact segment-triangle distances on
        non-convex parts instead of coal's). At the stop the kernel also returns every
        (link, part) pair within the contact margin with the part's nearest point and the
        capsule's normal there; the face, feature and normal come from
        :meth:`ContactScene.surface_contact` (the capsule's normal at edges and vertices), as in
        :meth:`ContactScene.link_contacts` (which still serves overlaps at the open hand)."""
        code, s, j, d, evals, near = _geometry.search(f.packed, scene.kernel_object, s_max, self.gap_tol,
                                                     int(self.newton), self.slab_below, int(self.broad_phase),
                                                     self.margin)
        if code == 1:
            return FingerContactResult(f.name, NO_CONTACT, None, f.ratios * s_max, (), None, evals,
                                       f"{f.name}: no contact up to s = {s_max:g}")
        if any(item[2] <= 0.0 for item in near):  # only at the open hand: overlap depths are coal's
            self._place_finger_planar(scene, f, s)
            overlap = self._open_overlap(scene, f, j, d, evals) if s == 0.0 else None
            return overlap or self._result(scene, f, s, j, mode, evals)
        contacts = [scene.surface_contact(f.links[jn], pn, x, 0.0, n if any(n) else None, (e[:3], e[3:]))
                    for jn, pn, _dn, x, n, e in near]
        return self._finish(f, s, j, mode, evals, contacts)

    def _search_planar(self, scene: ContactScene, f: _Finger, s_max: float, mode: str) -> FingerContactResult:
        """:meth:`_search` with the planar kinematics (same steps, plain floats)."""
        if f.packed is not None and self.compiled and scene.kernel_object is not None:
            return self._search_compiled(scene, f, s_max, mode)
        tol = self.gap_tol
        lev = 0.5 * tol
        n = len(f.links)
        V = [float(v) for v in f.speed]
        evals = 0
        inf = math.inf
        slab = self.newton
        slab_below = self.slab_below
        links = f.links
        pl = f.planar
        place = self._place_planar_link
        place_at = self._place_planar_at
        measure = scene.link_distance_witness
        hull = self.hull_above
        slab_step = self._slab_step_planar
        horizon = [0.0] * n
        os = _planar_origins(pl, 0.0, n - 1)
        for j, link in enumerate(links):
            if self.broad_phase and self._sweep_misses_planar(scene, f, j, 0.0, s_max):
                horizon[j] = inf
                continue
            trig = place(scene, f, 0.0, j, os[j])  # (links never measured are placed on return)
            d, wl, wo = measure(link, inf, slab, hull)
            evals += 1
            if d <= tol:
                overlap = self._open_overlap(scene, f, j, d, evals)
                if overlap is not None:
                    self._place_finger_planar(scene, f, 0.0)
                    return overlap
                return self._result(scene, f, 0.0, j, mode, evals)
            step = (d - lev) / V[j]
            if slab and d < slab_below:
                st = slab_step(scene, f, j, os, trig, wl, wo, lev)
                if st > step:
                    step = st
            horizon[j] = step
        guard = 0
        rng = range(n)
        while True:
            j = min(rng, key=horizon.__getitem__)
            s = horizon[j]
            if s >= s_max:
                self._place_finger_planar(scene, f, s_max)
                return FingerContactResult(f.name, NO_CONTACT, None, f.ratios * s_max, (), None, evals,
                                           f"{f.name}: no contact up to s = {s_max:g}")
            os, trig = place_at(scene, f, s, j)
            d, wl, wo = measure(links[j], inf, slab, hull)
            evals += 1
            if d <= tol:
                return self._result(scene, f, s, j, mode, evals)
            step = (d - lev) / V[j]
            if slab and d < slab_below:
                st = slab_step(scene, f, j, os, trig, wl, wo, lev)
                if st > step:
                    step = st
            horizon[j] = s + step
            guard += 1
            if guard > 1_000_000:  # cannot happen: every step is >= (gap_tol - lev) / V
                raise ContactError(f"{f.name}: first-contact search did not converge")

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
        if f.planar is not None and self.planar:
            return self._search_planar(scene, f, s_max, mode)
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
            d, wl, wo = scene.link_distance_witness(link, witness=slab, hull_above=self.hull_above)
            evals += 1
            if d <= tol:
                return self._open_overlap(scene, f, j, d, evals) or self._result(scene, f, 0.0, j, mode, evals)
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
            d, wl, wo = scene.link_distance_witness(f.links[j], witness=slab, hull_above=self.hull_above)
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

    def _open_overlap(self, scene: ContactScene, f: _Finger, j: int, d: float, evals: int) -> FingerContactResult | None:
        """``in_collision_at_open`` when link j, placed at s = 0 at distance d, overlaps the object
        deeper than gap_tol (coal's depth), else None."""
        if d > 0.0:
            return None
        link = f.links[j]
        contacts = scene.link_contacts(link, self.margin)
        depth = max((c.depth for c in contacts), default=0.0)
        if depth <= self.gap_tol:
            return None
        return FingerContactResult(f.name, IN_COLLISION_AT_OPEN, None, np.zeros(len(f.links)), tuple(contacts), link,
                                   evals, f"{f.name}: {link} already overlaps the object by {depth:.3g} m at s = 0 (open hand)")

    def _result(self, scene: ContactScene, f: _Finger, s: float, j: int, mode: str, evals: int) -> FingerContactResult:
        """The finger stopped at fold s by link j, with its contacts there."""
        if f.planar is not None and self.planar:
            self._place_finger_planar(scene, f, s)
        else:
            self._place_finger(scene, f, s)
        return self._finish(f, s, j, mode, evals, scene.contacts(f.links, self.margin))

    @staticmethod
    def _finish(f: _Finger, s: float, j: int, mode: str, evals: int, contacts: Sequence[Contact]) -> FingerContactResult:
        link = f.links[j]
        status = CONTACT
        msg = f"{f.name}: {link} touches at s = {s:.6f}"
        if mode == "tip_first" and j != len(f.links) - 1:
            status = PROXIMAL_FIRST
            msg = f"{f.name}: {link} touches before the fingertip link at s = {s:.6f} (tip_first rejects it)"
        return FingerContactResult(f.name, status, s, f.ratios * s, tuple(contacts), link, evals, msg)

    def close_hand(self, obj: GraspObject, s_max: float = 1.0, mode: str = "any_link") -> HandClosure:
        """First contacts of every finger, and the palm's contacts, with ``obj``."""
        if mode not in MODES:
            raise ContactError(f"unknown first-contact mode {mode!r} (one of {', '.join(MODES)})")
        if not (math.isfinite(s_max) and s_max >= 0.0):
            raise ContactError(f"s_max must be a finite fold >= 0, got {s_max}")
        scene = self.scene(obj)  # once: first_contact would re-check the object's pose per finger
        s_max = float(s_max)
        results = {name: self._search(scene, f, s_max, mode) for name, f in self.fingers.items()}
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
