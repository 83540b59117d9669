"""First contact: close each finger along its cam path until it touches the object.

The first contact is the smallest fold ``s`` in ``[0, s_max]`` at which a link of the finger
comes within ``gap_tol`` (m) of the object (statuses and results:
:mod:`handgrasp_ros.contacts.closure`). It is found by **conservative advancement**, which can
never step past a thin plate or a corner: each link keeps a certified horizon ``h_j``
(``d_j > gap_tol / 2`` on ``[0, h_j)``); the finger is collision free on ``[0, min_j h_j]``;
the link with the smallest horizon is re-measured there, until a link is within ``gap_tol``
(contact) or every horizon passes ``s_max`` (no contact). Each step is the longer of two
certified steps, the Lipschitz one ``(d_j - gap_tol/2) / V_j`` and the second-order one, and a
link whose whole sweep misses the object is never measured (the sweep model and the
certificates: :mod:`handgrasp_ros.contacts.sweep`).

There is one search loop (:meth:`FirstContactSolver._search`); the planar and the general finger
differ only in the sweep it calls (:class:`~handgrasp_ros.contacts.sweep.PlanarSweep` on the
finger's planar chain, :class:`~handgrasp_ros.contacts.sweep.FingerSweep` on the tree's general
chain for a finger that is not planar, with the reason in
:attr:`FirstContactSolver.not_planar`). Planar capsule fingers against objects whose parts are
all queried with coal (the suite's hands, every object but ``use_coal=False``) run the same loop
compiled (:mod:`handgrasp_ros.contacts.kernel`, :attr:`FirstContactSolver.compiled`); the kernel
also returns, at the stop, each (link, part) pair within the contact margin with the part's
nearest point and the capsule's surface normal there (the contact normal at an edge or a vertex),
so the contacts need only the face and feature lookup (coal still measures overlaps at the open
hand). The Python loop stays for the other cases, for an install without a C compiler, and as the
reference the tests check the kernel against.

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
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from handgrasp_ros.contacts import kernel
from handgrasp_ros.contacts.closure import (
    CONTACT,
    GAP_TOL,
    IN_COLLISION_AT_OPEN,
    MODES,
    NO_CONTACT,
    PROXIMAL_FIRST,
    FingerContactResult,
    HandClosure,
)
from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.contacts.contact_query import DEFAULT_MARGIN, ContactScene, _bounding_sphere
from handgrasp_ros.contacts.hand_geometry import HandGeometry
from handgrasp_ros.contacts.sweep import FingerSweep, PlanarSweep
from handgrasp_ros.exceptions import ContactError
from handgrasp_ros.objects.body import GraspObject

#: Default :attr:`FirstContactSolver.slab_below`, m.
SLAB_BELOW = math.inf

#: Default :attr:`FirstContactSolver.hull_above`, m.
HULL_ABOVE = 3e-4

#: Most solvers :func:`solver_for` keeps (least recently used first out).
SOLVER_CACHE_SIZE = 4


@dataclass
class FingerSearch:
    """What the search knows of one finger.

    Attributes:
        name: the finger.
        links: its links, proximal first.
        ratios: ``dtheta/ds`` per joint (rad per unit fold).
        general: its sweep on the tree's general chain (always there: the reference).
        planar: its sweep on its planar chain, or None (the reason in ``not_planar``).
        not_planar: why the finger has no planar chain ("" when it has one).
        packed: the planar finger as the compiled kernel's buffer (None: not every link is one
            capsule, or not planar).
    """

    name: str
    links: tuple[str, ...]
    ratios: np.ndarray
    general: FingerSweep
    planar: PlanarSweep | None
    not_planar: str = ""
    packed: np.ndarray | None = None

    @property
    def joints(self) -> list:
        """The joints moving its links (:class:`~handgrasp_ros.hand.chain.JointInfo`, MCP first)."""
        return self.general.joints


class FirstContactSolver:
    """First contacts of a hand's fingers with objects; caches the collision scene per object.

    Args:
        kin: the hand's :class:`~handgrasp_ros.kinematics.HandKinematics` (config, cam, the
            parsed URDF and the planar chains).
        hand: its collision geometry (default: built from ``kin``'s parsed URDF).
        gap_tol: a link this close (m) touches.
        margin: contacts are reported for links this close (m) at the contact fold.
        use_coal: coal for the object parts (GJK/EPA on convex ones, a BVH bounded by its convex
            hull on non-convex ones); False: python-fcl BVH everywhere.
        newton: also take the certified second-order (Newton-like) step from the witness
            direction (see :mod:`handgrasp_ros.contacts.sweep`); False: Lipschitz steps only.
        broad_phase: skip links whose whole sweep cannot reach the object's bounding spheres.
    """

    def __init__(self, kin, hand: HandGeometry | None = None, gap_tol: float = GAP_TOL,
                 margin: float = DEFAULT_MARGIN, *, use_coal: bool = True, newton: bool = True,
                 broad_phase: bool = True) -> None:
        self.kin = kin
        self.use_coal = bool(use_coal)
        self.newton = bool(newton)
        self.broad_phase = bool(broad_phase)
        #: planar fingers move on their planar chain (False: every finger on the general chain)
        self.planar = True
        #: planar capsule fingers against coal-queried parts search in compiled code
        #: (:mod:`~handgrasp_ros.contacts.kernel`, same steps; False or not built: in Python)
        self.compiled = kernel.COMPILED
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
        tree = self.hand.tree
        chains = ({**kin.not_planar, **kin.planar_chains} if tree is kin.tree else tree.finger_chains(kin.config))
        self.fingers: dict[str, FingerSearch] = {}
        for fc in kin.config.fingers:
            ratios = np.asarray(kin.cable.joint_per_fold(fc.name), dtype=float)
            chain = chains[fc.name]
            f = FingerSearch(fc.name, tuple(fc.link_names), ratios, FingerSweep(self.hand, fc.name, fc.link_names, ratios),
                             None if isinstance(chain, str) else PlanarSweep(self.hand, fc.name, chain),
                             chain if isinstance(chain, str) else "")
            if f.planar is not None:
                f.packed = kernel.pack_finger(f.planar, [_bounding_sphere(self.hand.shapes[l])[1] if l in self.hand.shapes
                                                         else 0.0 for l in f.links])
            self.fingers[fc.name] = f
        #: finger -> why it searches on the general chain (its joints do not all turn about one axis)
        self.not_planar = {f.name: f.not_planar for f in self.fingers.values() if f.planar is None}
        self._scene: ContactScene | None = None
        self._scene_key: tuple | None = None
        self._scene_obj: GraspObject | None = None

    def sweep(self, finger: str | FingerSearch) -> FingerSweep:
        """The sweep the search uses for a finger: its planar one when it has one and
        :attr:`planar` is on, else the general one."""
        f = self.fingers[finger] if isinstance(finger, str) else finger
        return f.planar if f.planar is not None and self.planar else f.general

    # ---------------------------------------------------------------- scene cache
    def scene(self, obj: GraspObject) -> ContactScene:
        """The collision scene of ``obj`` (reused while the object's geometry is the same; the
        pose is updated). One scene is kept, keyed on the ids of the object's collision parts,
        which it keeps alive so that the ids stay unique."""
        key = tuple(id(p) for p in obj.collision_parts)
        if self._scene is None or key != self._scene_key:
            self._scene = ContactScene(self.hand, obj, self.finger_of_link, use_coal=self.use_coal)
            self._scene_key = key
            self._scene_obj = obj  # keep the meshes alive so their ids stay unique
        elif not np.array_equal(self._scene.pose, obj.pose):
            self._scene.set_object_pose(obj.pose)
        return self._scene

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

    def _search(self, scene: ContactScene, f: FingerSearch, s_max: float, mode: str) -> FingerContactResult:
        """The conservative advancement of one finger (the module docstring): one loop for the
        planar and the general sweep; the compiled kernel when it applies."""
        sweep = self.sweep(f)
        if sweep is f.planar and f.packed is not None and self.compiled and scene.kernel_object is not None:
            return self._search_compiled(scene, f, s_max, mode)
        tol = self.gap_tol
        lev = 0.5 * tol  # certificates are at this level: d > lev on [0, horizon)
        n = len(f.links)
        V = sweep.speed
        evals = 0
        inf = math.inf
        slab = self.newton
        slab_below = self.slab_below
        links = f.links
        place = sweep.place
        measure = scene.link_distance_witness
        hull = self.hull_above
        slab_step = sweep.slab_step
        horizon = [0.0] * n  # link j is certified clear of the object (d > lev) on [0, horizon[j])
        # s = 0: broad phase over the whole sweep, then overlap or touch?
        for j, link in enumerate(links):
            if self.broad_phase and sweep.sweep_misses(scene, j, 0.0, s_max):
                horizon[j] = inf
                continue
            state = place(scene, 0.0, j)  # (links never measured are placed on return)
            d, wl, wo = measure(link, inf, slab, hull)
            evals += 1
            if d <= tol:
                overlap = self._open_overlap(scene, f, j, d, evals)
                if overlap is not None:
                    sweep.place_finger(scene, 0.0)
                    return overlap
                return self._result(scene, f, 0.0, j, mode, evals)
            step = (d - lev) / V[j]
            if slab and d < slab_below:
                st = slab_step(scene, j, state, wl, wo, lev)
                if st > step:
                    step = st
            horizon[j] = step
        # conservative advancement, per-link horizons (Lipschitz and second-order certificates)
        guard = 0
        rng = range(n)
        while True:
            j = min(rng, key=horizon.__getitem__)
            s = horizon[j]
            if s >= s_max:
                sweep.place_finger(scene, s_max)
                return FingerContactResult(f.name, NO_CONTACT, None, f.ratios * s_max, (), None, evals,
                                           f"{f.name}: no contact up to s = {s_max:g}")
            state = place(scene, s, j)
            d, wl, wo = measure(links[j], inf, slab, hull)
            evals += 1
            if d <= tol:
                return self._result(scene, f, s, j, mode, evals)
            step = (d - lev) / V[j]
            if slab and d < slab_below:
                st = slab_step(scene, j, state, wl, wo, lev)
                if st > step:
                    step = st
            horizon[j] = s + step
            guard += 1
            if guard > 1_000_000:  # cannot happen: every step is >= (gap_tol - lev) / V
                raise ContactError(f"{f.name}: first-contact search did not converge")

    def _search_compiled(self, scene: ContactScene, f: FingerSearch, s_max: float, mode: str) -> FingerContactResult:
        """:meth:`_search` in compiled code (:func:`~handgrasp_ros.contacts.kernel.search`). The
        face, feature and normal of each near pair at the stop come from
        :meth:`ContactScene.surface_contact` (the capsule's normal at edges and vertices), as in
        :meth:`ContactScene.link_contacts` (which still serves overlaps at the open hand)."""
        code, s, j, d, evals, near = kernel.search(f.packed, scene, s_max, self.gap_tol, self.newton,  # type: ignore[arg-type]
                                                   self.slab_below, self.broad_phase, self.margin)
        if code == 1:
            return FingerContactResult(f.name, NO_CONTACT, None, f.ratios * s_max, (), None, evals,
                                       f"{f.name}: no contact up to s = {s_max:g}")
        if any(item[2] <= 0.0 for item in near):  # only at the open hand: overlap depths are coal's
            f.planar.place_finger(scene, s)  # type: ignore[union-attr]
            overlap = self._open_overlap(scene, f, j, d, evals) if s == 0.0 else None
            return overlap or self._result(scene, f, s, j, mode, evals)
        contacts = [scene.surface_contact(f.links[jn], pn, x, 0.0, n if any(n) else None, (e[:3], e[3:]))
                    for jn, pn, _dn, x, n, e in near]
        return self._finish(f, s, j, mode, evals, contacts)

    def _open_overlap(self, scene: ContactScene, f: FingerSearch, j: int, d: float,
                      evals: int) -> FingerContactResult | None:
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

    def _result(self, scene: ContactScene, f: FingerSearch, s: float, j: int, mode: str, evals: int) -> FingerContactResult:
        """The finger stopped at fold s by link j, with its contacts there."""
        self.sweep(f).place_finger(scene, s)
        return self._finish(f, s, j, mode, evals, scene.contacts(f.links, self.margin))

    @staticmethod
    def _finish(f: FingerSearch, s: float, j: int, mode: str, evals: int, contacts: Sequence[Contact]) -> FingerContactResult:
        link = f.links[j]
        status = CONTACT
        msg = f"{f.name}: {link} touches at s = {s:.6f}"
        if mode == "tip_first" and j != len(f.links) - 1:
            status = PROXIMAL_FIRST
            msg = f"{f.name}: {link} touches before the fingertip link at s = {s:.6f} (tip_first rejects it)"
        return FingerContactResult(f.name, status, s, f.ratios * s, tuple(contacts), link, evals, msg)


#: id(kin) -> (kin, its solver), least recently used first; at most SOLVER_CACHE_SIZE entries
_SOLVERS: OrderedDict[int, tuple[object, FirstContactSolver]] = OrderedDict()


def solver_for(kin) -> FirstContactSolver:
    """A cached :class:`FirstContactSolver` per kinematics object.

    The cache is bounded: it keeps the :data:`SOLVER_CACHE_SIZE` most recently used solvers
    (least recently used evicted first). An entry is keyed on ``id(kin)`` and holds ``kin``
    itself, so an id cannot be reused by another object while its entry lives; an evicted
    kinematics object (and its solver, collision shapes and scene) is freed once nothing else
    holds it."""
    key = id(kin)
    entry = _SOLVERS.get(key)
    if entry is None or entry[0] is not kin:
        entry = (kin, FirstContactSolver(kin))
        _SOLVERS[key] = entry
        while len(_SOLVERS) > SOLVER_CACHE_SIZE:
            _SOLVERS.popitem(last=False)
    else:
        _SOLVERS.move_to_end(key)
    return entry[1]


def first_contact(kin, obj: GraspObject, finger: str, s_max: float = 1.0, mode: str = "any_link") -> FingerContactResult:
    """The first contact of one finger of the hand ``kin`` with ``obj`` (see the module docstring)."""
    return solver_for(kin).first_contact(obj, finger, s_max, mode)


def close_hand(kin, obj: GraspObject, s_max: float = 1.0, mode: str = "any_link") -> HandClosure:
    """Close every finger of ``kin`` on ``obj`` until first contact; see :class:`HandClosure`."""
    return solver_for(kin).close_hand(obj, s_max, mode)


__all__ = ["CONTACT", "GAP_TOL", "HULL_ABOVE", "IN_COLLISION_AT_OPEN", "MODES", "NO_CONTACT", "PROXIMAL_FIRST",
           "SLAB_BELOW", "SOLVER_CACHE_SIZE", "FingerContactResult", "FingerSearch", "FirstContactSolver",
           "HandClosure", "close_hand", "first_contact", "solver_for"]
