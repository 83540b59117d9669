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

from dataclasses import dataclass

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.contacts.search import solver_for
from handgrasp_ros.evaluation import GraspEvaluation, cable_excursion_per_fold, fold_jacobians
from handgrasp_ros.grasp.produced import CompliantGrasp, ProducedForces, PullRange, pull_range
from handgrasp_ros.grasp.transmission import finger_tensions, transmission_shares
from handgrasp_ros.grasp.verdict import MIN_GRASP_CONTACTS
from handgrasp_ros.kinematics.model import HandKinematics

#: reason codes of this verdict (the weak verdict's where they mean the same)
OK, NO_CONTACT, TOO_FEW_CONTACTS, TENSION_OVER_LIMIT = "ok", "no_contact", "too_few_contacts", "tension_over_limit"
#: no pull up to the wearer's maximum makes the produced forces hold the object
SLIPS_AT_EVERY_PULL = "slips_at_every_pull"
#: The verdict holds only when the grasp also holds at this multiple of its least pull, and tells
#: the wearer that pull: no one sets a cable force to better than a few tens of percent, and a
#: grasp that holds only in a sliver of pulls is one the dynamic check drops (the agreement
#: benchmark's tuning set: 8 of the 10 produced-force holds narrower than 1.5x dropped).
PULL_MARGIN: float = 1.5
#: holds somewhere, but not over [least pull, PULL_MARGIN x least pull]
NARROW_PULL_RANGE = "narrow_pull_range"
#: Links this close to the object (m) where the hand stopped are gap elements: the object may
#: settle onto them (a cup rolls onto the thumb's proximal link as it is let go); half the
#: displacement at which the object counts as moved away.
NEAR_GAP_M: float = 0.005


@dataclass(frozen=True)
class HoldingVerdict:
    """The verdict on the forces the hand produces.

    Attributes:
        holds: it holds at some pull up to the wearer's fatigue-free limit.
        reason_code, reason: why (not).
        transmission: how the pull was split; shares: each finger's fraction of it.
        least_pull_N: the least wearer's pull at which it holds, N (None: none up to the maximum).
        most_pull_N: the largest pull at which it still holds, N.
        ejects_above: it stops holding above ``most_pull_N`` (below the wearer's maximum).
        pull_N: the pull the wearer is told, :data:`PULL_MARGIN` x ``least_pull_N``, N (None when
            it does not hold there).
        limit_N: the wearer's fatigue-free limit, N.
        tensions_N: per finger the cable tension at ``pull_N`` (or at the maximum), N.
        forces: what the contacts do at that pull (:class:`ProducedForces`; at the least pull when
            the range is too narrow, at the maximum when it holds nowhere).
    """

    holds: bool
    reason_code: str
    reason: str
    transmission: str
    shares: dict[str, float]
    least_pull_N: float | None
    most_pull_N: float | None
    ejects_above: bool
    pull_N: float | None
    limit_N: float
    tensions_N: dict[str, float]
    forces: ProducedForces | None

    def to_dict(self) -> dict:
        """JSON-ready (the forces as lists)."""
        f = self.forces
        return {
            "holds": self.holds, "reason_code": self.reason_code, "reason": self.reason,
            "transmission": self.transmission, "shares": self.shares, "least_pull_N": self.least_pull_N,
            "most_pull_N": self.most_pull_N, "ejects_above": self.ejects_above, "pull_N": self.pull_N,
            "limit_N": self.limit_N,
            "tensions_N": self.tensions_N,
            "forces_N": None if f is None else [[float(v) for v in row] for row in f.forces],
            "sliding_contacts": None if f is None else list(f.slipping),
            "open_contacts": None if f is None else list(f.open_contacts),
            "fingers_at_stop": None if f is None else list(f.at_limit),
        }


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


def near_links(kin: HandKinematics, evaluation: GraspEvaluation, margin: float = NEAR_GAP_M) -> list[tuple[Contact, float]]:
    """The hand's links within ``margin`` (m) of the object where the hand stopped, other than
    the grasp's contacts: per (link, object part) its nearest contact and its gap, m (>= 0)."""
    scene = solver_for(kin).scene(evaluation.object)
    scene.place_angles(dict(zip(kin.joint_names, (float(a) for a in evaluation.angles))))
    touching = {(c.link, c.part) for c in evaluation.result.contacts}
    out = []
    for link in scene.links:
        for c, sd in scene.link_gaps(link, margin):
            if (c.link, c.part) not in touching:
                out.append((c, max(float(sd), 0.0)))
    return out


def compliant_grasp(kin: HandKinematics, evaluation: GraspEvaluation) -> tuple[CompliantGrasp, list[Contact]]:
    """The compliant system of ``evaluation``'s grasp: its contacts, and the links within
    :data:`NEAR_GAP_M` of the object as gap elements; with every contact of it, in its order."""
    contacts = list(evaluation.result.contacts)
    near = near_links(kin, evaluation)
    every = contacts + [c for c, _ in near]
    grasp = CompliantGrasp(every, evaluation.object.centroid_palm, fold_jacobians(kin, every, evaluation.angles),
                           cable_excursion_per_fold(kin), evaluation.result.w_ext, evaluation.settings.mu,
                           fold_room(kin, evaluation.folds), gaps=[0.0] * len(contacts) + [g for _, g in near])
    return grasp, every


def forces_at_pull(kin: HandKinematics, evaluation: GraspEvaluation, pull_N: float,
                   transmission: str | None = None) -> ProducedForces:
    """The forces the hand produces on ``evaluation``'s grasp at one wearer's pull ``pull_N`` (N)
    through the transmission (the hand config's unless given); ``holds`` says whether they hold it."""
    least = evaluation.result.tension
    shares = transmission_shares(kin.config, transmission or kin.config.transmission,
                                 least.tensions_N if least is not None and least.feasible else {})
    grasp, _ = compliant_grasp(kin, evaluation)
    return grasp.forces_at(finger_tensions(shares, pull_N))


def produced_holding(kin: HandKinematics, evaluation: GraspEvaluation, transmission: str | None = None) -> HoldingVerdict:
    """Judge ``evaluation``'s grasp by the forces the hand produces (module doc).

    ``transmission`` overrides the hand config's (``whippletree`` or ``independent``: the latter
    splits the pull in the proportions of the least-tension solution)."""
    r, s = evaluation.result, evaluation.settings
    kind = transmission or kin.config.transmission
    least = r.tension.tensions_N if r.tension is not None and r.tension.feasible else {}
    shares = transmission_shares(kin.config, kind, least)
    limit = s.fatigue_free_fraction * s.wearer_max_cable_force_N
    p_max = s.wearer_max_cable_force_N
    contacts = r.contacts

    def verdict(holds: bool, code: str, reason: str, pr: PullRange | None = None, pull: float = p_max,
                forces: ProducedForces | None = None) -> HoldingVerdict:
        return HoldingVerdict(holds, code, reason, kind, shares, None if pr is None else pr.least_pull_N,
                              None if pr is None else pr.most_pull_N, bool(pr is not None and pr.ejects_above),
                              pull if holds or code == TENSION_OVER_LIMIT else None, limit,
                              finger_tensions(shares, pull), forces)

    if not contacts:
        return verdict(False, NO_CONTACT, "no contact between the hand and the object")
    grasp, every = compliant_grasp(kin, evaluation)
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
