"""Does the hand, as it is strung, hold the object? The verdict on the forces it produces.

:func:`produced_holding` takes a closed hand (:class:`~handgrasp_ros.evaluation.GraspEvaluation`)
and judges it with :mod:`~handgrasp_ros.grasp.produced`: the wearer's one pull ``P`` reaches the
fingers through the hand's transmission (:mod:`~handgrasp_ros.grasp.transmission`), the
mechanism's compliance decides the contact forces, and the grasp holds at ``P`` when those
forces keep the object in place. It reports the least pull at which it holds, the range of pulls
over which it holds (a harder squeeze can eject), and, when it holds nowhere up to the wearer's
maximum, what happens there. It says "holds" only when the grasp also holds at
:data:`PULL_MARGIN` times its least pull, the pull it tells the wearer. Palm frame, SI units;
core (no rclpy).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp.analysis import GraspResult
from handgrasp_ros.grasp.produced import (
    CompliantGrasp,
    HoldingVerdict,
    ProducedForces,
    PullRange,
    TendonJoints,
    pull_range,
)
from handgrasp_ros.grasp.transmission import finger_tensions, transmission_shares
from handgrasp_ros.grasp.verdict import MIN_GRASP_CONTACTS, ReasonCode
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.settings import GraspSettings

#: The reason codes of this verdict (the weak verdict's where they mean the same).
OK, NO_CONTACT, TOO_FEW_CONTACTS = ReasonCode.OK, ReasonCode.NO_CONTACT, ReasonCode.TOO_FEW_CONTACTS
TENSION_OVER_LIMIT = ReasonCode.TENSION_OVER_LIMIT
SLIPS_AT_EVERY_PULL, NARROW_PULL_RANGE = ReasonCode.SLIPS_AT_EVERY_PULL, ReasonCode.NARROW_PULL_RANGE

#: The verdict holds only when the grasp also holds at this multiple of its least pull, and tells
#: the wearer that pull: no one sets a cable force to better than a few tens of percent, and a
#: grasp that holds only in a sliver of pulls is one the dynamic check drops (the agreement
#: benchmark's tuning set: 8 of the 10 produced-force holds narrower than 1.5x dropped).
PULL_MARGIN: float = 1.5
#: Links this close to the object (m) where the hand stopped are gap elements: the object may
#: settle onto them (a cup rolls onto the thumb's proximal link as it is let go); half the
#: displacement at which the object counts as moved away.
NEAR_GAP_M: float = 0.005


def fold_room(kin: HandKinematics, folds: dict[str, float]) -> dict[str, tuple[float, float]]:
    """Per finger how far its fold may open (< 0) and close (> 0) from ``folds`` within every
    joint's limits (the cam keeps ``theta_j = r_j s``)."""
    out = {}
    for f in kin.config.fingers:
        r = np.asarray(f.joint_per_fold, dtype=float)
        lo = max(l / rj for (l, _), rj in zip(f.joint_limits, r))
        hi = min(h / rj for (_, h), rj in zip(f.joint_limits, r))
        out[f.name] = (lo - folds[f.name], hi - folds[f.name])
    return out


def folds_of(kin: HandKinematics, angles: np.ndarray) -> dict[str, float]:
    """Per finger its fold at joint angles ``angles`` (rad, suite order; on the cam line)."""
    q = np.asarray(angles, dtype=float)
    return {f: kin.cable.fold_from_joint_angles(f, q[kin.cable.finger_slice(f)])[0] for f in kin.config.finger_names}


def transmission_of(kin: HandKinematics, settings: GraspSettings) -> str:
    """The transmission ``settings`` ask for (``hand``: the hand config's)."""
    return kin.config.transmission if settings.transmission == "hand" else settings.transmission


def near_links(kin: HandKinematics, obj: GraspObject, angles: np.ndarray, contacts: list[Contact] | tuple[Contact, ...],
               margin: float = NEAR_GAP_M) -> list[tuple[Contact, float]]:
    """The hand's links within ``margin`` (m) of ``obj`` at joint angles ``angles``, other than
    the grasp's ``contacts``: per (link, object part) its nearest contact and its gap, m (>= 0)."""
    from handgrasp_ros.contacts.search import solver_for  # coal: only where a grasp is judged this way

    scene = solver_for(kin).scene(obj)
    scene.place_angles(dict(zip(kin.joint_names, (float(a) for a in angles))))
    touching = {(c.link, c.part) for c in contacts}
    out = []
    for link in scene.links:
        for c, sd in scene.link_gaps(link, margin):
            if (c.link, c.part) not in touching:
                out.append((c, max(float(sd), 0.0)))
    return out


def tendon_joints(kin: HandKinematics, angles: np.ndarray, fingers) -> tuple[TendonJoints, np.ndarray]:
    """The joints of ``fingers`` as the compliant grasp's coordinates (the finger as printed): each
    its tendon's moment arm and return cord (:attr:`FingerConfig.tendon`), its angle in ``angles``
    and its room within its limits; with their columns in the suite's joint order."""
    names, owner, r, k, theta, room, cols = [], [], [], [], [], [], []
    q = np.asarray(angles, dtype=float)
    for f in kin.config.fingers:
        if f.name not in fingers:
            continue
        t = f.tendon
        for j, (name, (lo, hi)) in enumerate(zip(f.joint_names, f.joint_limits)):
            col = kin.joint_names.index(name)
            th = float(q[col])
            names.append(name), owner.append(f.name), theta.append(th), room.append((lo - th, hi - th))
            r.append(t.r[j]), k.append(t.k[j]), cols.append(col)
    return TendonJoints(tuple(names), tuple(owner), r, k, theta, room), np.array(cols, dtype=int)


def compliant_grasp(kin: HandKinematics, obj: GraspObject, angles: np.ndarray, result: GraspResult,
                    mu: float) -> tuple[CompliantGrasp, list[Contact]]:
    """The compliant system of the grasp ``result`` analysed at ``angles``: its contacts, and the
    links within :data:`NEAR_GAP_M` of the object as gap elements; with every contact of it, in its order.
    With ``finger_model: tendon`` its coordinates are the touching fingers' joints, each balancing
    its own torque (``J_j^T f = r_j T - k_j theta_j``); else one fold per finger."""
    contacts = list(result.contacts)
    near = near_links(kin, obj, angles, contacts)
    every = contacts + [c for c, _ in near]
    gaps = [0.0] * len(contacts) + [g for _, g in near]
    links, points = [c.link for c in every], [c.point for c in every]
    if kin.config.finger_model == "tendon":
        joints, cols = tendon_joints(kin, angles, {c.finger for c in every})
        J = kin.joint_point_jacobians(links, points, angles)[:, :, cols]
        return CompliantGrasp(every, obj.centroid_palm, J, {}, result.w_ext, mu, gaps=gaps, joints=joints), every
    j_s = kin.fold_jacobians(links, points, angles)
    grasp = CompliantGrasp(every, obj.centroid_palm, j_s, {f.name: f.cable_excursion for f in kin.config.fingers},
                           result.w_ext, mu, fold_room(kin, folds_of(kin, angles)), gaps=gaps)
    return grasp, every


def _shares(kin: HandKinematics, result: GraspResult, kind: str) -> dict[str, float]:
    least = result.tension
    return transmission_shares(kin.config, kind, least.tensions_N if least is not None and least.feasible else {})


def forces_at_pull(kin: HandKinematics, obj: GraspObject, angles: np.ndarray, result: GraspResult,
                   settings: GraspSettings, pull_N: float) -> ProducedForces:
    """The forces the hand produces on the grasp ``result`` at one wearer's pull ``pull_N`` (N)
    through ``settings``' transmission; ``holds`` says whether they hold it."""
    grasp, _ = compliant_grasp(kin, obj, angles, result, settings.mu)
    return grasp.forces_at(finger_tensions(_shares(kin, result, transmission_of(kin, settings)), pull_N))


def produced_holding(kin: HandKinematics, obj: GraspObject, angles: np.ndarray, result: GraspResult,
                     settings: GraspSettings) -> HoldingVerdict:
    """Judge the grasp ``result`` (analysed at joint angles ``angles`` on ``obj``) by the forces
    the hand produces (module doc), through ``settings``' transmission (``independent`` splits the
    pull in the proportions of the least-tension solution)."""
    r, s = result, settings
    kind = transmission_of(kin, s)
    shares = _shares(kin, r, kind)
    limit = s.limit_N
    p_max = s.wearer_max_cable_force_N
    contacts = r.contacts
    every: list[Contact] = list(contacts)

    def verdict(holds: bool, code: ReasonCode, reason: str, pr: PullRange | None = None, pull: float = p_max,
                forces: ProducedForces | None = None) -> HoldingVerdict:
        return HoldingVerdict(holds, code, reason, kind, shares, None if pr is None else pr.least_pull_N,
                              None if pr is None else pr.most_pull_N, bool(pr is not None and pr.ejects_above),
                              pull if holds or code is TENSION_OVER_LIMIT else None, limit,
                              finger_tensions(shares, pull), tuple(every), forces)

    if not contacts:
        return verdict(False, NO_CONTACT, "no contact between the hand and the object")
    grasp, every = compliant_grasp(kin, obj, angles, r, s.mu)
    pr = pull_range(grasp, shares, p_max)
    names = [c.link for c in every]
    if pr.least_pull_N is None:
        f = pr.at_least
        what = f.reason
        if f.slipping:
            what += ": " + ", ".join(names[i] for i in f.slipping) + " at the friction limit"
        if f.at_limit:
            what += "; pushed to its joint stop: " + ", ".join(f.at_limit)
        return verdict(False, SLIPS_AT_EVERY_PULL, f"at no pull up to {p_max:.0f} N does the hand hold it ({what})",
                       forces=f)
    span = f"holds for pulls {pr.least_pull_N:.2f}-{pr.most_pull_N:.1f} N" + (
        " (a harder squeeze ejects it)" if pr.ejects_above else "")
    pull = PULL_MARGIN * pr.least_pull_N
    at_pull = grasp.forces_at(finger_tensions(shares, pull)) if pull <= p_max else None
    if at_pull is None or not at_pull.holds:
        return verdict(False, NARROW_PULL_RANGE,
                       f"{span}, but not at {PULL_MARGIN:g}x its least pull ({pull:.2f} N): a wearer cannot keep "
                       "the pull that close to its edge", pr, forces=pr.at_least)
    if pull > limit:
        return verdict(False, TENSION_OVER_LIMIT,
                       f"{span}: the wearer's pull {pull:.1f} N ({PULL_MARGIN:g}x the least) exceeds the "
                       f"fatigue-free limit {limit:.1f} N", pr, pull, at_pull)
    if len(contacts) < MIN_GRASP_CONTACTS:
        return verdict(True, TOO_FEW_CONTACTS, f"{span}, resting on one contact ({names[0]}); pull {pull:.2f} N",
                       pr, pull, at_pull)
    return verdict(True, OK, f"{span}; pull {pull:.2f} N ({kind}, {len(contacts)} contacts)", pr, pull, at_pull)


def judged_by_produced_forces(kin: HandKinematics, obj: GraspObject, angles: np.ndarray, result: GraspResult,
                              settings: GraspSettings) -> GraspResult:
    """``result`` (the weak analysis) with its verdict replaced by :func:`produced_holding`'s:
    ``holds``, ``reason`` and ``reason_code`` are the produced-force verdict's, ``holding`` keeps
    it whole (least pull, pull range, the pull the wearer is told, the forces) and
    ``weak_reason_code`` what the weak verdict said."""
    hv = produced_holding(kin, obj, angles, result, settings)
    return dataclasses.replace(result, holds=hv.holds, reason=hv.reason, reason_code=hv.reason_code,
                               stability="produced", holding=hv, weak_reason_code=result.reason_code)
