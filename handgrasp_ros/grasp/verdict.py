"""The grasp verdict: does it hold, and one human reason why (not).

Rules, checked in this order (the first that applies gives ``reason_code``):

1. ``NO_CONTACT``: no contact at all -> does not hold.
2. ``SOLVER_FAILURE``: no solver gave a verified answer: the exact NNLS path, its OSQP
   fallback and Clarabel's interior-point method (the last resort) all failed their
   checks (the last status quoted). Not expected on a well-posed problem (see README,
   "When the verdict is solver_failure").
3. ``GRAVITY_NOT_RESISTIBLE``: a solver proved the min-norm QP infeasible: the external
   (gravity + extra) wrench is not in the span of the contacts' friction cones; or,
   with cables, it is only balanced with some cable pushing (T_i < 0).
4. ``TENSION_OVER_LIMIT``: the least total cable tension exceeds the wearer's
   fatigue-free limit ``fatigue_free_fraction x wearer_max_cable_force_N``.
5. ``TOO_FEW_CONTACTS``: it holds, but with fewer than ``MIN_GRASP_CONTACTS`` = 2
   contacts (any contact model) it is no grasp: the object only rests on one contact
   and can never be force closure. ``holds`` stays True (the object does not fall),
   the level is WARN.
6. ``OK``: it holds; the reason says whether it is force closure and, if not, why.

Before these, a contact deeper than :data:`OVERLAP_DEPTH_M` means the object overlaps the open
hand (:func:`overlapping`): ``OBJECT_OVERLAPS_HAND``, no forces are computed (grasp_node's
verdict of such a cloud; the planner's inadmissible presentations). The other codes of
:class:`ReasonCode` are set outside :func:`decide`: ``WIDER_THAN_APERTURE`` is a plan's
(nothing holds because the object is wider than the open hand), ``BAD_INPUT`` a batch row whose
object could not be loaded, ``OBJECT_NOT_SYNCHRONISED`` the verdict of a node that cannot get
the object owner's current object (nothing analysed), ``EVALUATION_FAILED`` a plan candidate whose evaluation raised.

With ``stability: produced`` (:mod:`handgrasp_ros.holding`) the verdict is on the forces the
hand produces at the wearer's one pull: ``NO_CONTACT``, ``TOO_FEW_CONTACTS`` and
``TENSION_OVER_LIMIT`` (the pull the wearer is told exceeds the limit) mean what they mean here;
``SLIPS_AT_EVERY_PULL``: at no pull up to the wearer's maximum do the produced forces hold the
object (the reason names the contacts at their friction limit and the fingers pushed to a stop);
``NARROW_PULL_RANGE``: they hold it, but not also at 1.5x the least pull (no wearer keeps a pull
that close to an edge).

The level of a verdict (:func:`level`) is ``OK`` (holds, force closure), ``WARN`` (holds only)
or ``ERROR`` (does not hold); a plan's candidate is ``OK`` only when it holds within the
fatigue-free limit (:func:`plan_level`).

"Cannot hold" has one value, :data:`CANNOT_HOLD_N` = NaN: the least total cable tension of a
grasp that does not hold (``GraspResult.cable_tension_N``), and the required tension when no
forces balance gravity (``GraspResult.required_cable_tension_N``). Messages and rows carry it
as NaN: ``/grasp/cable_tension``, the verdict's ``cable_tension_N`` key-value (``nan``),
``/grasp/plan/scores``, the batch CSV; JSON (``handgrasp plan --json``) and the study's Parquet
as null (:mod:`handgrasp_ros.grasp.result_row`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from enum import Enum

from handgrasp_ros.contacts.closure import GAP_TOL
from handgrasp_ros.contacts.contact import Contact

#: Fewest contacts that make a grasp (below this the object can only rest on it).
MIN_GRASP_CONTACTS: int = 2
#: The cable tension of a grasp that cannot hold, N (see the module doc).
CANNOT_HOLD_N: float = math.nan
#: The reason of ``EVALUATION_FAILED``.
EVALUATION_FAILED_REASON = "evaluation failed"


class ReasonCode(str, Enum):
    """Why a grasp holds or not (JSON value = the lower-case name)."""

    OK = "ok"
    NO_CONTACT = "no_contact"
    TOO_FEW_CONTACTS = "too_few_contacts"
    GRAVITY_NOT_RESISTIBLE = "gravity_not_resistible"
    TENSION_OVER_LIMIT = "tension_over_limit"
    SOLVER_FAILURE = "solver_failure"
    OBJECT_OVERLAPS_HAND = "object_overlaps_hand"
    WIDER_THAN_APERTURE = "wider_than_aperture"
    BAD_INPUT = "bad_input"
    OBJECT_NOT_SYNCHRONISED = "object_not_synchronised"
    EVALUATION_FAILED = "error"
    SLIPS_AT_EVERY_PULL = "slips_at_every_pull"
    NARROW_PULL_RANGE = "narrow_pull_range"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def decide(
    labels: list[str],
    model_name: str,
    model_min_contacts: int,
    eq,
    tension,
    force_closure: bool,
    rank_G: int,
) -> tuple[bool, ReasonCode, str]:
    """Apply the rules of the module doc.

    Args:
        labels: one label per contact (its link name).
        model_name: contact model name.
        model_min_contacts: fewest contacts for force closure with that model.
        eq: the min-norm :class:`EquilibriumResult` (None when there are no contacts).
        tension: the :class:`TensionResult` or None when cables were not given.
        force_closure: result of the force-closure test.
        rank_G: numerical rank of the primitive wrenches.

    Returns:
        ``(holds, reason_code, reason)``.
    """
    k = len(labels)
    who = f"{_plural(k, 'contact')} ({', '.join(labels)})"
    if k == 0:
        return False, ReasonCode.NO_CONTACT, "no contact between the hand and the object"
    if not eq.feasible:
        if eq.infeasible:
            msg = f"gravity wrench is not in the span of the friction cones of {who}"
            if k < MIN_GRASP_CONTACTS:
                msg += "; a single contact can only hold an object resting on it"
            return False, ReasonCode.GRAVITY_NOT_RESISTIBLE, msg
        return False, ReasonCode.SOLVER_FAILURE, f"no verified solution ({eq.solver}: {eq.status})"
    if tension is not None:
        if not tension.feasible:
            st = tension.equilibrium.status
            if tension.equilibrium.infeasible or "cable pushes" in st:
                return (False, ReasonCode.GRAVITY_NOT_RESISTIBLE,
                        f"the contact forces of {who} balance gravity only with a cable pushing: "
                        f"no solution with every cable tension T_i >= 0")
            return (False, ReasonCode.SOLVER_FAILURE,
                    f"no verified solution of the least-tension problem ({tension.equilibrium.solver}: {st})")
        if not tension.within_limit:
            return (False, ReasonCode.TENSION_OVER_LIMIT,
                    f"total cable tension {tension.total_N:.1f} N exceeds the wearer's fatigue-free limit "
                    f"{tension.limit_N:.1f} N ({100 * tension.fatigue_free_fraction:.0f}% of "
                    f"{tension.wearer_max_cable_force_N:.0f} N)")
    if k < MIN_GRASP_CONTACTS:
        return (True, ReasonCode.TOO_FEW_CONTACTS,
                f"holds against gravity but is not force closure: only {who}; a grasp needs at least "
                f"{MIN_GRASP_CONTACTS} contacts, the object merely rests on it")
    if force_closure:
        return True, ReasonCode.OK, f"holds; force closure with {who}"
    if k < model_min_contacts:
        why = f"{_plural(k, 'contact')} < {model_min_contacts}, the fewest for force closure with {model_name} contacts"
    elif rank_G < 6:
        why = f"the contact wrenches span only {rank_G} of 6 dimensions"
    else:
        why = "the origin is not strictly inside the convex hull of the primitive contact wrenches"
    return True, ReasonCode.OK, f"holds against gravity but is not force closure: {why}"


# ---------------------------------------------------------------------------------------------
# The overlap rule (grasp_node's verdict of a cloud, the planner's admissible presentations).

#: A contact deeper than this (m) means the object overlaps the hand: the touching tolerance of
#: the first-contact search (:data:`handgrasp_ros.contacts.closure.GAP_TOL`; a finger that
#: overlaps the object this deep at the open hand is ``in_collision_at_open``).
OVERLAP_DEPTH_M: float = GAP_TOL


def overlapping(contacts: Iterable[Contact]) -> list[Contact]:
    """The contacts deeper than :data:`OVERLAP_DEPTH_M`: the object overlaps the hand there
    (a touching contact has depth ~0); empty when it does not."""
    return [c for c in contacts if c.depth > OVERLAP_DEPTH_M]


def overlap_reason(deep: Sequence[Contact]) -> str:
    """The reason of the ``OBJECT_OVERLAPS_HAND`` verdict for the overlapping contacts ``deep``."""
    links = sorted({c.link for c in deep})
    depth = max(c.depth for c in deep)
    return (f"the object overlaps the open hand ({', '.join(links)}, up to {depth:.3g} m deep): "
            f"move the object out of the hand; no forces are computed")


# ---------------------------------------------------------------------------------------------
# Levels (DiagnosticStatus OK / WARN / ERROR in messages).

OK, WARN, ERROR = "OK", "WARN", "ERROR"


def level(holds: bool, force_closure: bool, reason_code: ReasonCode) -> str:
    """``OK`` (holds, force closure), ``WARN`` (holds only, or on too few contacts), ``ERROR``
    (does not hold; also an overlap, a bad input, a failed evaluation)."""
    if not holds:
        return ERROR
    return OK if force_closure and reason_code is ReasonCode.OK else WARN


def plan_level(holds_in_limit: bool) -> str:
    """Level of a plan's candidate: ``OK`` when it holds within the fatigue-free limit, else ``ERROR``."""
    return OK if holds_in_limit else ERROR
