"""Grasp results -> ROS messages: wrenches and the verdict (DiagnosticArray); markers: :mod:`~handgrasp_ros.ros.markers`.

Conversions only: the numbers come from :func:`handgrasp_ros.grasp.analyse_grasp`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3, WrenchStamped
from std_msgs.msg import Header

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp import GraspResult, verdict
from handgrasp_ros.grasp.result_row import result_fields
from handgrasp_ros.grasp.verdict import ReasonCode

#: The verdict's levels (:func:`handgrasp_ros.grasp.verdict.level`) as DiagnosticStatus levels.
LEVELS = {verdict.OK: DiagnosticStatus.OK, verdict.WARN: DiagnosticStatus.WARN, verdict.ERROR: DiagnosticStatus.ERROR}
STATUS_NAME = "handgrasp_ros: grasp"


@dataclass(frozen=True)
class ResultOutputs:
    """The numbers of one analysis as the result topics carry them (see :func:`result_outputs`).

    Attributes:
        wrenches: finger (and ``palm`` when the palm touches) -> (6,) wrench on the object,
            N / N m, palm frame, about the object centroid.
        net: (6,) their sum.
        forces: (3,) force per contact, N (the markers' arrows).
        tension_N: least total cable tension, N; NaN when the grasp cannot hold
            (``GraspResult.cable_tension_N``; the verdict carries ``required_cable_tension_N``).
    """

    wrenches: dict[str, np.ndarray]
    net: np.ndarray
    forces: list[np.ndarray]
    tension_N: float


def result_outputs(result: GraspResult, wrenches: Mapping[str, np.ndarray], fingers: Sequence[str]) -> ResultOutputs:
    """The one meaning of "cannot hold" on every result topic.

    The grasp holds (verdict ``holds = true``): the wrenches are those of its contact forces (the
    min-norm forces; with ``stability: produced`` the forces the hand produces at the wearer's
    pull, :func:`handgrasp_ros.grasp.finger_wrenches.result_wrenches`), so ``/grasp/wrench/net`` = -m g (gravity_direction x 9.80665 m/s^2 x mass), and
    ``/grasp/cable_tension`` is the least total tension (within the limit; with ``produced``
    the wearer's pull the verdict tells, which the transmission splits into the per-finger
    ``cable_tension_<finger>_N``).
    It cannot hold (``holds = false``: no contact, gravity not resistible, tension over the
    limit, solver failure): every wrench (net included) is zero, the hand holds nothing, and
    the tension is NaN (:data:`handgrasp_ros.grasp.verdict.CANNOT_HOLD_N`,
    ``result.cable_tension_N``); the verdict says why (``reason_code``) and carries the tension
    the balancing forces would need, when they exist, as ``required_cable_tension_N``. The tension
    is the only result topic that can carry a non-finite value.

    ``wrenches``: finger -> (6,) wrench of the analysis (missing fingers touch nothing).
    """
    names = list(fingers) + (["palm"] if "palm" in wrenches else [])
    if result.holds:
        out = {f: np.asarray(wrenches.get(f, np.zeros(6)), dtype=float) for f in names}
        forces = [np.asarray(f, dtype=float) for f in result.contact_forces_N]
    else:
        out = {f: np.zeros(6) for f in names}
        forces = [np.zeros(3) for _ in result.contacts]
    net = np.sum(list(out.values()), axis=0) if out else np.zeros(6)
    return ResultOutputs(out, net, forces, result.cable_tension_N)


def wrench_msg(w: np.ndarray, header: Header) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header = header
    msg.wrench.force = Vector3(x=float(w[0]), y=float(w[1]), z=float(w[2]))
    msg.wrench.torque = Vector3(x=float(w[3]), y=float(w[4]), z=float(w[5]))
    return msg


def key_value(key: str, value) -> KeyValue:
    """A diagnostic key-value: booleans ``true``/``false``, floats to 9 significant digits (``nan``)."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = "nan" if math.isnan(value) else f"{value:.9g}"
    else:
        text = str(value)
    return KeyValue(key=key, value=text)


#: The verdict's key-values from :func:`~handgrasp_ros.grasp.result_row.result_fields`, in order
#: (``object``, ``mass_kg``, ``solve_time_ms`` and the per-finger loads follow them).
VERDICT_KEYS: tuple[str, ...] = (
    "holds", "reason_code", "cone_decided", "solver", "pyramid_reason_code", "equilibrium", "force_closure",
    "force_closure_margin", "epsilon", "contacts", "cable_tension_N", "required_cable_tension_N",
    "cable_tension_ratio", "stability",
)
#: With ``stability: produced``, the produced-force verdict's key-values after those.
PRODUCED_KEYS: tuple[str, ...] = ("weak_reason_code", "transmission", "least_pull_N", "most_pull_N", "ejects_above")
_PER_FINGER = ("normal_force_", "cable_tension_")


def verdict_msg(result: GraspResult, header: Header, object_name: str, mass: float, solve_time_s: float,
                object_keys: Sequence[tuple[str, object]] = ()) -> DiagnosticArray:
    """The verdict: level OK (holds + force closure) / WARN (holds only) / ERROR, the reason, key-values.

    The key-values are the result's row (:func:`~handgrasp_ros.grasp.result_row.result_fields`,
    NaN as ``nan``): ``cable_tension_N`` is the value of ``/grasp/cable_tension`` for the same
    stamp (NaN when it cannot hold), so the verdict is the stamped source of the tension.
    ``object_keys``: the identity of the object analysed (``object_revision``, ``object_id``),
    after ``mass_kg``."""
    st = DiagnosticStatus(level=LEVELS[result.level], name=STATUS_NAME, message=result.reason, hardware_id=object_name)
    row = result_fields(result)
    values = [(k, row[k]) for k in VERDICT_KEYS] + [(k, row[k]) for k in PRODUCED_KEYS if k in row]
    values += [("object", object_name), ("mass_kg", float(mass)), *object_keys,
               ("solve_time_ms", 1e3 * float(solve_time_s))]
    values += [(k, v) for p in _PER_FINGER for k, v in row.items()
               if k.startswith(p) and k.endswith("_N") and k not in VERDICT_KEYS]
    st.values = [key_value(k, v) for k, v in values]
    return DiagnosticArray(header=header, status=[st])


def overlap_verdict_msg(header: Header, deep: Sequence[Contact], object_name: str, mass: float,
                        object_keys: Sequence[tuple[str, object]] = ()) -> DiagnosticArray:
    """The ERROR verdict of an object that overlaps the open hand at the contacts ``deep``
    (:func:`handgrasp_ros.grasp.verdict.overlapping`; ``reason_code`` ``object_overlaps_hand``):
    no forces were computed; ``overlap_depth_m`` is the deepest contact's depth, m."""
    code = ReasonCode.OBJECT_OVERLAPS_HAND
    st = DiagnosticStatus(level=LEVELS[verdict.level(False, False, code)], name=STATUS_NAME,
                          message=verdict.overlap_reason(deep), hardware_id=object_name)
    st.values = [key_value(k, v) for k, v in (
        ("holds", False), ("reason_code", code.value), ("equilibrium", False),
        ("force_closure", False), ("contacts", len(deep)), ("overlap_depth_m", float(max(c.depth for c in deep))),
        ("object", object_name), ("mass_kg", float(mass)), *object_keys)]
    return DiagnosticArray(header=header, status=[st])


def unsynchronised_verdict_msg(header: Header, reason: str, contacts: int,
                               object_keys: Sequence[tuple[str, object]] = ()) -> DiagnosticArray:
    """The ERROR verdict of a node that cannot get the object owner's current object
    (``reason_code`` ``object_not_synchronised``, message ``reason``): nothing was
    analysed; ``object_keys`` name the last object this node had (not used)."""
    code = ReasonCode.OBJECT_NOT_SYNCHRONISED
    st = DiagnosticStatus(level=LEVELS[verdict.level(False, False, code)], name=STATUS_NAME, message=reason)
    st.values = [key_value(k, v) for k, v in (
        ("holds", False), ("reason_code", ReasonCode.OBJECT_NOT_SYNCHRONISED.value), ("equilibrium", False),
        ("force_closure", False), ("contacts", int(contacts)), ("cable_tension_N", float("nan")), *object_keys)]
    return DiagnosticArray(header=header, status=[st])
