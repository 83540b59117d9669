"""One grasp, end to end: close the hand on an object, then analyse the contacts.

This is the core's top-level call (no rclpy): ``handgrasp evaluate``, the demo and the
benchmarks use :func:`evaluate_grasp`; grasp_node, which receives contacts and joint
states over ROS, uses :func:`analyse_contacts` on them. Palm frame, SI units.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp import GraspResult, analyse_grasp
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.body import GraspObject

if TYPE_CHECKING:  # imported where used: grasp_node needs only analyse_contacts, and the
    # first-contact solver loads coal (~30 MB resident)
    from handgrasp_ros.contacts import HandClosure


@dataclass(frozen=True)
class GraspSettings:
    """How a grasp is closed and analysed.

    Attributes:
        fold: the commanded fold s in [0, 1] (each finger stops at its first contact).
        mode: first-contact rule, ``any_link`` or ``tip_first`` (Hwang 2025's).
        mu: Coulomb friction coefficient.
        model: contact model: ``frictionless``, ``hard_finger`` or ``soft_finger``.
        cone_facets: facets of the inscribed friction pyramid.
        cone: ``pyramid`` (the linearised cone; a "cannot hold" / "over the limit" is
            confirmed on the exact cone before it is reported) or ``exact`` (the exact
            Coulomb cone, SOCP, throughout); see ``grasp.analysis.analyse_grasp``.
        gravity_direction: unit gravity direction in the palm frame (the hand can be
            held in any orientation; (0, 0, -1) is palm down).
        compute_epsilon: True / False / None (only when force closure).
        compute_volume: also the wrench-hull volume (the whole 6-D hull; slower).
        wearer_max_cable_force_N: the wearer's maximum cable force, N.
        fatigue_free_fraction: the fraction of it sustainable without fatigue.
    """

    fold: float = 1.0
    mode: str = "any_link"
    mu: float = 0.5
    model: str = "hard_finger"
    cone_facets: int = 8
    gravity_direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    compute_epsilon: bool | None = None
    compute_volume: bool = False
    wearer_max_cable_force_N: float = 200.0
    fatigue_free_fraction: float = 0.2
    cone: str = "pyramid"

    def with_(self, **changes) -> GraspSettings:
        return replace(self, **changes)


@dataclass(frozen=True)
class GraspEvaluation:
    """A closed hand and its grasp analysis.

    Attributes:
        object: the object grasped.
        closure: first contact of every finger.
        folds: stopped fold per finger, ``s_i = min(s, s_contact_i)``.
        angles: stopped joint angles (rad, suite order).
        result: the grasp analysis (forces, tension, closure, quality, verdict).
        timings_s: wall time of ``close`` and ``analyse``, s.
    """

    object: GraspObject
    settings: GraspSettings
    closure: HandClosure
    folds: dict[str, float]
    angles: np.ndarray
    result: GraspResult
    timings_s: dict[str, float] = field(default_factory=dict)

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
                     settings: GraspSettings = GraspSettings()) -> GraspResult:
    """Analyse contacts found at joint angles ``angles`` on ``obj`` (forces, tension, verdict)."""
    omega = fold_angular_jacobians(kin, contacts, angles) if settings.model == "soft_finger" else None
    return analyse_grasp(
        contacts,
        obj.centroid_palm,
        obj.mass,
        j_s=fold_jacobians(kin, contacts, angles),
        dx_ds=cable_excursion_per_fold(kin),
        gravity_direction=settings.gravity_direction,
        mu=settings.mu,
        model=settings.model,
        cone_facets=settings.cone_facets,
        characteristic_length=obj.characteristic_length,
        compute_epsilon=settings.compute_epsilon,
        compute_volume=settings.compute_volume,
        wearer_max_cable_force_N=settings.wearer_max_cable_force_N,
        fatigue_free_fraction=settings.fatigue_free_fraction,
        omega_s=omega,
        cone=settings.cone,
    )


def evaluate_grasp(kin: HandKinematics, obj: GraspObject, settings: GraspSettings = GraspSettings()) -> GraspEvaluation:
    """Close every finger on ``obj`` up to ``settings.fold`` and analyse the grasp."""
    t0 = time.perf_counter()
    from handgrasp_ros.contacts import close_hand

    closure = close_hand(kin, obj, s_max=settings.fold, mode=settings.mode)
    folds = closure.folds(settings.fold)
    angles = kin.angles_from_folds(folds)
    contacts = closure.contacts_at(settings.fold)
    t1 = time.perf_counter()
    result = analyse_contacts(kin, obj, contacts, angles, settings)
    t2 = time.perf_counter()
    return GraspEvaluation(obj, settings, closure, folds, angles, result, {"close": t1 - t0, "analyse": t2 - t1, "total": t2 - t0})
