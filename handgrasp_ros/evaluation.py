"""One grasp, end to end: close the hand on an object, then analyse the contacts.

This is the core's top-level call (no rclpy): ``handgrasp evaluate``, the demo and the
benchmarks use :func:`evaluate_grasp`; grasp_node, which receives contacts and joint
states over ROS, uses :func:`analyse_contacts` on them. Palm frame, SI units.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from handgrasp_ros.contacts.closure import IN_COLLISION_AT_OPEN
from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp import GraspResult, analyse_grasp
from handgrasp_ros.holding import judged_by_produced_forces
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.settings import DEFAULTS, GraspSettings

if TYPE_CHECKING:  # imported where used: grasp_node needs only analyse_contacts, and the
    # first-contact solver loads coal (~30 MB resident)
    from handgrasp_ros.contacts import HandClosure


@dataclass(frozen=True)
class GraspEvaluation:
    """A closed hand and its grasp analysis.

    Attributes:
        object: the object grasped.
        closure: first contact of every finger.
        folds: stopped fold per finger, ``s_i = min(s, s_contact_i)`` (its first contact).
        angles: stopped joint angles (rad, suite order); with tendon fingers the wrapped ones.
        result: the grasp analysis (forces, tension, closure, quality, verdict).
        timings_s: wall time of ``close`` and ``analyse``, s.
        wrapping: with ``finger_model: tendon``, how each finger closed on the object
            (:class:`~handgrasp_ros.contacts.wrapping.WrapResult`: the closing sequence); else None.
        contacts: the contacts the hand made, those :attr:`result` analysed: the first contacts
            up to the fold, or with tendon fingers the wrapped ones at the fold
            (:func:`~handgrasp_ros.contacts.wrapping.wrapped_hand`; the first-contact ``mode``,
            Hwang 2025's rule for the coupled finger, does not apply to a finger that wraps).
    """

    object: GraspObject
    settings: GraspSettings
    closure: HandClosure
    folds: dict[str, float]
    angles: np.ndarray
    result: GraspResult
    timings_s: dict[str, float] = field(default_factory=dict)
    wrapping: dict | None = None
    contacts: tuple[Contact, ...] = ()

    @property
    def closing_folds(self) -> dict[str, float]:
        """Per finger the fold the wrist must command for the grasp as analysed: its first contact
        (:attr:`folds`), or with a tendon finger the pull at which its last link touched."""
        out = dict(self.folds)
        for f, w in (self.wrapping or {}).items():
            if w.last_touch_fold is not None and self.closure.results[f].status != IN_COLLISION_AT_OPEN:
                out[f] = w.last_touch_fold
        return out

    def to_dict(self) -> dict:
        """JSON-ready: object, settings, per-finger first contacts, and the analysis."""
        o = self.object
        d = {
            "object": {"name": o.name, "kind": o.kind, "mass_kg": float(o.mass),
                       "centroid_m": [float(v) for v in o.centroid_palm],
                       "position_m": [float(v) for v in o.pose[:3, 3]],
                       "characteristic_length_m": float(o.characteristic_length)},
            "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.settings.__dict__.items()},
            "fingers": {
                f: {"status": r.status, "s_contact": r.s_contact, "s_stop": self.folds[f],
                    "first_link": r.first_link, "message": r.message}
                for f, r in self.closure.results.items()
            },
            "joint_angles_rad": [float(a) for a in self.angles],
        }
        d.update(self.result.to_dict())
        d["timings_s"] = {**d.get("timings_s", {}), **{f"pipeline_{k}": v for k, v in self.timings_s.items()}}
        return d


def fold_jacobians(kin: HandKinematics, contacts: Sequence[Contact], angles: np.ndarray) -> np.ndarray:
    """(k, 3) per contact: the contact point's velocity per unit fold of its finger, m.

    ``j_s = J_c dtheta/ds`` for a point fixed to the touching link; zero for palm contacts.
    """
    return kin.fold_jacobians([c.link for c in contacts], [c.point for c in contacts], angles)


def fold_angular_jacobians(kin: HandKinematics, contacts: Sequence[Contact], angles: np.ndarray) -> np.ndarray:
    """(k, 3) per contact: its link's angular velocity per unit fold, rad, palm frame (zero on the palm)."""
    return kin.fold_angular_jacobians([c.link for c in contacts], angles)


def cable_excursion_per_fold(kin: HandKinematics) -> dict[str, float]:
    """dx/ds per finger, m: the cable excursion of a full fold (the cam is linear in s)."""
    return {f.name: f.cable_excursion for f in kin.config.fingers}


def analyse_contacts(kin: HandKinematics, obj: GraspObject, contacts: Sequence[Contact], angles: np.ndarray,
                     settings: GraspSettings = DEFAULTS) -> GraspResult:
    """Analyse contacts found at joint angles ``angles`` on ``obj`` (forces, tension, verdict).

    With ``settings.stability == "produced"`` the verdict is on the forces the hand produces at the
    wearer's pull (:func:`handgrasp_ros.holding.judged_by_produced_forces`), the weak analysis kept
    beside it."""
    omega = fold_angular_jacobians(kin, contacts, angles) if settings.model == "soft_finger" else None
    result = analyse_grasp(
        contacts,
        obj.centroid_palm,
        obj.mass,
        settings,
        j_s=fold_jacobians(kin, contacts, angles),
        dx_ds=cable_excursion_per_fold(kin),
        characteristic_length=obj.characteristic_length,
        omega_s=omega,
    )
    if settings.stability == "produced":
        t0 = time.perf_counter()
        result = judged_by_produced_forces(kin, obj, angles, result, settings)
        result.timings_s["produced"] = time.perf_counter() - t0
    return result


def evaluate_grasp(kin: HandKinematics, obj: GraspObject, settings: GraspSettings = DEFAULTS) -> GraspEvaluation:
    """Close every finger on ``obj`` up to ``settings.fold`` and analyse the grasp.

    With the hand config's ``finger_model: tendon`` each finger wraps the object
    (:func:`~handgrasp_ros.contacts.wrapping.wrap_hand`: the links beyond the first that touches
    keep curling) and the contacts and angles are the wrapped ones; a finger that overlaps the
    object at the open hand stays open with no contact, as the coupled finger does."""
    t0 = time.perf_counter()
    from handgrasp_ros.contacts import close_hand

    closure = close_hand(kin, obj, s_max=settings.fold, mode=settings.mode)
    folds = closure.folds(settings.fold)
    angles = kin.angles_from_folds(folds)
    wrapping = None
    if kin.config.finger_model == "tendon":
        from handgrasp_ros.contacts.wrapping import wrap_hand, wrapped_hand

        wrapping = wrap_hand(kin, obj, fold=settings.fold, closure=closure)
        stopped, contacts = wrapped_hand(kin, closure, wrapping, dict.fromkeys(kin.config.finger_names, settings.fold))
        for f, q in stopped.items():
            angles[kin.cable.finger_slice(f)] = q
    else:
        contacts = closure.contacts_at(settings.fold)
    t1 = time.perf_counter()
    result = analyse_contacts(kin, obj, contacts, angles, settings)
    t2 = time.perf_counter()
    return GraspEvaluation(obj, settings, closure, folds, angles, result, {"close": t1 - t0, "analyse": t2 - t1, "total": t2 - t0},
                           wrapping, tuple(contacts))
