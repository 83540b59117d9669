"""What each finger (and the palm) applies to the object: its wrench, its normal force, its tension.

``w_i = sum_{c on i} [f_c; (p_c - centroid) x f_c]`` (palm frame, N and N m); their sum
over the fingers and the palm balances the external wrench: ``sum_i w_i = -w_ext``.
The per-finger normal force (:func:`finger_normal_forces`) and cable tension
(:func:`finger_loads`) are defined here once; the verdict, the nodes, the Rerun log, the
batch rows, ``handgrasp evaluate`` and the demo table use them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np

from handgrasp_ros.contacts.contact import Contact

if TYPE_CHECKING:  # for the annotation only: the solvers need not load with this module
    from handgrasp_ros.grasp.cable_tension import TensionResult
    from handgrasp_ros.grasp.produced import HoldingVerdict


class _ContactForce(Protocol):
    @property
    def force_N(self) -> np.ndarray: ...


class AnalysedGrasp(Protocol):
    """What :func:`finger_loads` reads of a grasp analysis (``analysis.GraspResult``); named here,
    not imported, so that this module stays below ``analysis``, which uses it."""

    @property
    def contacts(self) -> Sequence[Contact]: ...

    @property
    def forces(self) -> Sequence[_ContactForce]: ...

    @property
    def tension(self) -> TensionResult | None: ...

    @property
    def holds(self) -> bool: ...

    @property
    def holding(self) -> HoldingVerdict | None: ...


def finger_wrenches(contacts: Sequence[Contact], forces: Sequence[np.ndarray], centroid: np.ndarray,
                    torsions: Sequence[float] | None = None) -> dict[str, np.ndarray]:
    """(6,) wrench [force; torque about ``centroid``] per finger (or ``palm``) from contact forces.

    ``torsions`` are soft-finger moments about each contact's normal (N m), when present.
    """
    out: dict[str, np.ndarray] = {}
    c0 = np.asarray(centroid, dtype=float)
    for k, (contact, f) in enumerate(zip(contacts, forces)):
        f = np.asarray(f, dtype=float)
        tau = np.cross(np.asarray(contact.point, dtype=float) - c0, f)
        if torsions is not None:
            tau = tau + torsions[k] * np.asarray(contact.normal, dtype=float)
        w = out.setdefault(contact.finger, np.zeros(6))
        w[:3] += f
        w[3:] += tau
    return out


def finger_normal_forces(contacts: Sequence[Contact], forces: Sequence[np.ndarray]) -> dict[str, float]:
    """The normal force of each finger (and the palm) on the object, N: the one definition.

    ``N_i = | sum_{c on i} f_n,c n_c |`` with ``f_n,c = max(f_c . n_c, 0)`` the normal component
    of contact force ``f_c`` on its inward unit normal ``n_c`` (palm frame); the normal part of
    the contact force decomposition ``f_c = f_n,c n_c + f_t,c`` (Hwang 2025; Murray, Li & Sastry
    1994, sec. 5.2). With one contact, ``N_i = f_n``.

    Why the magnitude of the vector sum and not ``sum_c f_n,c``: when two links of one finger
    touch, their normals differ, and the sum of the scalars adds forces along different
    directions; it is not the magnitude of any force the finger applies (two links pressing on
    opposite faces of a thin part would add up although their pushes cancel). The vector sum of
    the normal forces is a force, the finger's push along ``n_i = sum_c f_n,c n_c / N_i``; its
    magnitude equals the sum when the normals agree and is smaller otherwise. Friction is left
    out (the finger's whole force is the finger wrench's force part, ``/grasp/wrench/<finger>``),
    so the figure stays the squeeze the finger's cable produces.

    ``contacts`` and ``forces`` (N, (3,) each, palm frame) are paired in order; fingers
    without a contact are absent from the result.
    """
    vec: dict[str, np.ndarray] = {}
    for contact, f in zip(contacts, forces):
        n = np.asarray(contact.normal, dtype=float)
        f_n = max(float(np.dot(np.asarray(f, dtype=float), n)), 0.0)
        vec[contact.finger] = vec.get(contact.finger, np.zeros(3)) + f_n * n
    return {finger: float(np.linalg.norm(v)) for finger, v in vec.items()}


def finger_loads(result: AnalysedGrasp) -> tuple[dict[str, float], dict[str, float]]:
    """(normal force N per finger, cable tension N per finger) of a grasp analysis.

    With ``stability: produced`` (``result.holding``): the normal forces the hand produces at the
    wearer's pull (near links the object settled onto included) and the transmission's tensions.
    Otherwise normal forces: :func:`finger_normal_forces` of the min-norm contact forces (the verdict's
    ``normal_force_<finger>_N``, the Rerun plots, the demo table, the batch rows); empty
    without forces. Tensions: the least-tension solution's ``T_i`` (``cable_tension_<finger>_N``),
    empty when cables were not analysed. Both are kept also when the grasp cannot hold (what
    the balancing forces would need, as ``required_cable_tension_N``).
    """
    hv = result.holding
    if hv is not None:  # stability produced: the forces the hand produces and its tensions
        produced = hv.forces
        normal = ({} if produced is None
                  else finger_normal_forces(list(hv.contacts), [np.asarray(f) for f in produced.forces]))
        touching = {c.finger for c in result.contacts}
        normal = {f: v for f, v in normal.items() if v > 0.0 or f in touching}
        return normal, {f: float(v) for f, v in hv.tensions_N.items()}
    forces = [cf.force_N for cf in result.forces]
    normal = finger_normal_forces(result.contacts, forces) if forces else {}
    t = result.tension
    tension = {} if t is None else {f: float(v) for f, v in t.tensions_N.items()}
    return normal, tension


def result_wrenches(result: AnalysedGrasp, centroid: np.ndarray) -> dict[str, np.ndarray]:
    """(6,) wrench per finger (and the palm) that a grasp analysis applies to the object, about
    ``centroid`` (palm frame, m): its min-norm forces and torsions, or with ``stability: produced``
    the forces the hand produces at the wearer's pull (near links it settles onto included);
    empty when it does not hold."""
    if not result.holds:
        return {}
    hv = result.holding
    if hv is not None and hv.forces is not None:
        return finger_wrenches(list(hv.contacts), [np.asarray(f) for f in hv.forces.forces], centroid)
    forces = [cf.force_N for cf in result.forces]
    return finger_wrenches(result.contacts, forces, centroid, [cf.torsion_Nm for cf in result.forces]) if forces else {}
