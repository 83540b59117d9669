"""Candidates of a grasp plan: one presentation of the object, its evaluation and its rank key.

A *presentation* is the object's pose in the palm frame, written ``(c, R)``: ``c`` the palm-frame
position of the object's centre of mass (m) and ``R`` the rotation palm <- object; the object's
``T_palm_object`` is ``[R, c - R centroid; 0 1]`` (:func:`pose_matrix`). Parametrising by the
centre of mass keeps a rotation from swinging the object across the hand.

Ranking (:func:`rank_key`, larger is better), in this order:

1. admissible: the object does not overlap the open hand (no contact of the palm or of a finger
   ``in_collision_at_open`` deeper than :data:`~handgrasp_ros.grasp.verdict.OVERLAP_DEPTH_M`:
   :func:`~handgrasp_ros.grasp.verdict.overlapping`, grasp_node's rule), so it can be presented;
2. holds: equilibrium with every cable tension ``T_i >= 0`` and at least two contacts;
3. within the wearer's fatigue-free cable limit;
4. least total cable tension (the wearer's effort), N, in bins of 1 % of the fatigue-free limit;
5. hold probability (when computed, see :mod:`handgrasp_ros.planning.robustness`), then the
   Ferrari-Canny epsilon, then the exact tension.

Admissible grasps that do not hold are ordered by how many fingers touch and by the
force-closure margin, which gives a search a slope toward holding before anything holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from handgrasp_ros.contacts.closure import IN_COLLISION_AT_OPEN
from handgrasp_ros.evaluation import GraspEvaluation, evaluate_grasp
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.grasp import verdict
from handgrasp_ros.grasp.result_row import finite_or_none, result_fields
from handgrasp_ros.grasp.verdict import MIN_GRASP_CONTACTS, ReasonCode, overlapping
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.settings import GraspSettings
from handgrasp_ros.spatial import rpy_from_matrix

#: Width of a tension bin of :func:`rank_key`, as a fraction of the fatigue-free limit.
TENSION_BIN_FRACTION = 0.01

#: Tiers of :func:`rank_key`.
INADMISSIBLE, NO_HOLD, OVER_LIMIT, HOLDS = 0, 1, 2, 3


def presentation_pose(c: np.ndarray, R: np.ndarray, centroid: np.ndarray) -> np.ndarray:
    """``T_palm_object`` (4x4) of the presentation ``(c, R)`` of an object whose centre of
    mass is ``centroid`` (object frame, m)."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(c, dtype=float) - R @ np.asarray(centroid, dtype=float)
    return T


def admissible(ev: GraspEvaluation) -> bool:
    """True when the object does not overlap the open hand (it can be presented)."""
    at_open = [c for r in ev.closure.results.values() if r.status == IN_COLLISION_AT_OPEN for c in r.contacts]
    return not overlapping([*ev.closure.palm_contacts, *at_open])


def tier(ev: GraspEvaluation | None) -> int:
    """Rank tier of an evaluation (None: the evaluation failed on bad geometry)."""
    if ev is None or not admissible(ev):
        return INADMISSIBLE
    r = ev.result
    if len(r.contacts) < MIN_GRASP_CONTACTS:
        return NO_HOLD
    if r.holds and r.reason_code is ReasonCode.OK:
        return HOLDS
    if r.reason_code is ReasonCode.TENSION_OVER_LIMIT:
        return OVER_LIMIT
    return NO_HOLD


def holds_in_limit(ev: GraspEvaluation | None) -> bool:
    """True when the grasp holds within the wearer's fatigue-free cable limit."""
    return tier(ev) == HOLDS


def fingers_touching(ev: GraspEvaluation) -> int:
    """Fingers (and the palm) with a contact."""
    return len({c.finger for c in ev.result.contacts})


def tension_N(ev: GraspEvaluation | None) -> float:
    """Least total cable tension of the forces that balance gravity, N, also over the limit
    (``GraspResult.required_cable_tension_N``); NaN
    (:data:`~handgrasp_ros.grasp.verdict.CANNOT_HOLD_N`) when it does not hold physically."""
    return verdict.CANNOT_HOLD_N if ev is None else ev.result.required_cable_tension_N


def rank_key(ev: GraspEvaluation | None, hold_probability: float | None = None) -> tuple:
    """The ranking of the module docstring as a tuple (larger is better)."""
    k = tier(ev)
    if k == INADMISSIBLE:
        return (k, 0.0, 0.0, 0.0, 0.0)
    assert ev is not None
    if k == NO_HOLD:
        return (k, float(fingers_touching(ev)), float(ev.result.force_closure_margin), 0.0, 0.0)
    eps = ev.result.epsilon
    t = tension_N(ev)
    return (k, -math.floor(t / tension_bin_N(ev)), -1.0 if hold_probability is None else float(hold_probability),
            0.0 if eps is None or not math.isfinite(eps) else float(eps), -t)


def tension_bin_N(ev: GraspEvaluation) -> float:
    """Tensions within one bin (1 % of the fatigue-free limit, N) rank as equal, so hold
    probability and epsilon decide between grasps the wearer cannot tell apart."""
    s = ev.settings
    return max(1e-9, TENSION_BIN_FRACTION * s.fatigue_free_fraction * s.wearer_max_cable_force_N)


def energy(key: tuple) -> float:
    """A scalar of :func:`rank_key` (smaller is better) for searches that need one (annealing).

    Tiers are 1000 apart; within a tier the tension (N) or the finger count sets the level.
    """
    k = key[0]
    if k >= OVER_LIMIT:
        return -1000.0 * k + min(999.0, -key[4])
    if k == NO_HOLD:
        return -1000.0 + 999.0 - 100.0 * key[1] - 10.0 * key[2]
    return 0.0


@dataclass
class Candidate:
    """One presentation of the object and its evaluation.

    Attributes:
        position: palm-frame position of the object's centre of mass, (3,), m.
        rotation: rotation palm <- object, (3, 3).
        pose: ``T_palm_object``, 4x4.
        evaluation: the hand closed on it (None when the evaluation raised on the geometry).
        index: which evaluation of the search it was (0-based).
        hold_probability: fraction of perturbed presentations that still hold within the
            limit (None until computed), reported from fresh draws independent of those that
            ranked it (:mod:`~handgrasp_ros.planning.robustness`).
        hold_probability_ci95: its 95 % Wilson score interval.
        worst_tension_N: the largest tension among those perturbed presentations that hold (the
            pull a wearer needs to be safe), N.
        selection_probability, selection_worst_tension_N: the same from the draws the plan
            ranked it on (biased high for the winner: not reported as its probability).
        demoted: with stability produced, a weak hold that the forces the hand produces did not
            hold at the search's probe pull (ranked as no hold until judged in full).
        probe_settle: how far the object settled at the probe pull, in units of the produced
            verdict's settle limit (the larger of displacement and rotation over theirs); a
            demoted candidate that settled less ranks higher.
    """

    position: np.ndarray
    rotation: np.ndarray
    pose: np.ndarray
    evaluation: GraspEvaluation | None
    index: int = 0
    hold_probability: float | None = None
    worst_tension_N: float | None = None
    demoted: bool = False
    probe_settle: float | None = None
    hold_probability_ci95: tuple[float, float] | None = None
    selection_probability: float | None = None
    selection_worst_tension_N: float | None = None

    @property
    def key(self) -> tuple:
        """:func:`rank_key` of this candidate (larger is better); a ``demoted`` weak hold (the
        planner's produced-force probe did not hold it) ranks as no hold."""
        ev = self.evaluation
        if self.demoted and ev is not None:  # above every weak no-hold (at most 5 fingers touch), least settle first
            settle = math.inf if self.probe_settle is None else self.probe_settle
            return (NO_HOLD, 6.0, -min(settle, 9.9), float(ev.result.force_closure_margin), 0.0)
        return rank_key(ev, self.selection_probability)

    @property
    def tier(self) -> int:
        return self.key[0]

    @property
    def admissible(self) -> bool:
        return self.tier > INADMISSIBLE

    @property
    def holds(self) -> bool:
        """Holds within the wearer's fatigue-free limit."""
        return self.tier == HOLDS

    @property
    def tension_N(self) -> float:
        return tension_N(self.evaluation)

    @property
    def tension_ratio(self) -> float:
        """Tension (with stability produced: the told pull) over the fatigue-free limit (NaN when
        it does not hold physically)."""
        ev = self.evaluation
        if ev is None:
            return math.nan
        t = ev.result.tension
        if ev.result.holding is None and not (t is not None and t.feasible):
            return math.nan
        return ev.result.cable_tension_ratio

    @property
    def epsilon(self) -> float:
        ev = self.evaluation
        e = None if ev is None else ev.result.epsilon
        return math.nan if e is None else float(e)

    @property
    def rpy(self) -> tuple[float, float, float]:
        """Roll-pitch-yaw of ``T_palm_object``, rad."""
        return rpy_from_matrix(self.rotation)

    def to_dict(self) -> dict:
        """JSON-ready: the object pose (origin and rpy, as ``evaluate --position --rpy`` takes
        them), the centre of mass, the verdict fields
        (:func:`~handgrasp_ros.grasp.result_row.result_fields`; NaN as null), the robustness,
        and when it holds the force each contact applies to the object behind the reported
        pull (``contact_forces``: link, point m and force N, palm frame; with stability produced
        the forces the hand produces at the wearer's pull).
        ``cable_tension_N`` is the tension the pose needs, also over the limit
        (``required_cable_tension_N``: the plan ranks poses over the limit too)."""
        ev = self.evaluation
        r = None if ev is None else ev.result
        if r is None:
            fields = {"level": verdict.ERROR, "reason_code": ReasonCode.EVALUATION_FAILED.value,
                      "reason": verdict.EVALUATION_FAILED_REASON, "required_cable_tension_N": None,
                      "cable_tension_ratio": None, "epsilon": None, "force_closure": False, "contacts": 0}
        else:
            fields = result_fields(r)
        return {
            "position_m": [float(v) for v in self.pose[:3, 3]],
            "rpy_rad": [float(v) for v in self.rpy],
            "centroid_m": [float(v) for v in self.position],
            "admissible": self.admissible,
            "holds": self.holds,
            "level": fields["level"],
            "reason_code": fields["reason_code"],
            "reason": fields["reason"],
            "cable_tension_N": finite_or_none(fields["required_cable_tension_N"]),
            "cable_tension_ratio": finite_or_none(fields["cable_tension_ratio"]),
            "epsilon": finite_or_none(fields["epsilon"]),
            "force_closure": fields["force_closure"],
            "num_contacts": fields["contacts"],
            "hold_probability": self.hold_probability,
            "hold_probability_ci95": None if self.hold_probability_ci95 is None else list(self.hold_probability_ci95),
            "worst_tension_N": finite_or_none(self.worst_tension_N),
            "selection_probability": self.selection_probability,
            "contact_forces": None if r is None or not self.holds else [
                {"link": c.link, "point_m": [float(v) for v in c.point], "force_N": [float(v) for v in f]}
                for c, f in zip(r.contacts, r.contact_forces_N)],
            "evaluation_index": self.index,
        }



def evaluate_presentation(kin, obj: GraspObject, c: np.ndarray, R: np.ndarray, settings: GraspSettings) -> Candidate:
    """Close the hand on ``obj`` presented at ``(c, R)`` (centre of mass in the palm frame, m;
    rotation palm <- object) and return it as a :class:`Candidate` (the planner's search and the
    robustness samples both evaluate presentations this way)."""
    T = presentation_pose(c, R, obj.centroid)
    try:
        ev = evaluate_grasp(kin, obj.with_pose(T), settings)
    except HandgraspError:  # a degenerate contact set: no grasp here, not the end of the plan
        ev = None
    return Candidate(np.asarray(c, dtype=float), np.asarray(R, dtype=float), T, ev)
