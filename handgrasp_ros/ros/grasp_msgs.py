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

from handgrasp_ros.grasp import GraspResult
from handgrasp_ros.grasp.finger_wrenches import finger_loads

LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}
STATUS_NAME = "handgrasp_ros: grasp"
#: ``reason_code`` of the verdict for an object overlapping the open hand.
OVERLAP_REASON_CODE = "object_overlaps_hand"
#: ``reason_code`` of the verdict of a node that cannot get the object owner's current object.
UNSYNCHRONISED_REASON_CODE = "object_not_synchronised"


@dataclass(frozen=True)
class ResultOutputs:
    """The numbers of one analysis as the result topics carry them (see :func:`result_outputs`).

    Attributes:
        wrenches: finger (and ``palm`` when the palm touches) -> (6,) wrench on the object,
            N / N m, palm frame, about the object centroid.
        net: (6,) their sum.
        forces: (3,) force per contact, N (the markers' arrows).
        tension_N: least total cable tension, N; NaN when the grasp cannot hold.
        required_tension_N: least total cable tension of the forces that balance gravity,
            N, even over the wearer's limit; NaN when no such forces exist.
    """

    wrenches: dict[str, np.ndarray]
    net: np.ndarray
    forces: list[np.ndarray]
    tension_N: float
    required_tension_N: float


def result_outputs(result: GraspResult, wrenches: Mapping[str, np.ndarray], fingers: Sequence[str]) -> ResultOutputs:
    """The one meaning of "cannot hold" on every result topic.

    The grasp holds (verdict ``holds = true``): the wrenches are those of the min-norm contact
    forces, so ``/grasp/wrench/net`` = -m g (gravity_direction x 9.80665 m/s^2 x mass), and
    ``/grasp/cable_tension`` is the least total tension (within the limit).
    It cannot hold (``holds = false``: no contact, gravity not resistible, tension over the
    limit, solver failure): every wrench (net included) is zero, the hand holds nothing, and
    the tension is NaN; the verdict says why (``reason_code``) and carries the tension the
    balancing forces would need, when they exist, as ``required_cable_tension_N``. The tension
    is the only result topic that can carry a non-finite value.

    ``wrenches``: finger -> (6,) wrench of the analysis (missing fingers touch nothing).
    """
    t = result.tension
    required = float(t.total_N) if t is not None and t.feasible and math.isfinite(t.total_N) else float("nan")
    names = list(fingers) + (["palm"] if "palm" in wrenches else [])
    if result.holds:
        out = {f: np.asarray(wrenches.get(f, np.zeros(6)), dtype=float) for f in names}
        forces = [np.asarray(cf.force_N, dtype=float) for cf in result.forces]
        tension = required
    else:
        out = {f: np.zeros(6) for f in names}
        forces = [np.zeros(3) for _ in result.contacts]
        tension = float("nan")
    net = np.sum(list(out.values()), axis=0) if out else np.zeros(6)
    return ResultOutputs(out, net, forces, tension, required)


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


def verdict_msg(result: GraspResult, header: Header, object_name: str, mass: float, solve_time_s: float,
                outputs: ResultOutputs | None = None, object_keys: Sequence[tuple[str, object]] = ()) -> DiagnosticArray:
    """The verdict: level OK (holds + force closure) / WARN (holds only) / ERROR, the reason, key-values.

    ``cable_tension_N`` is the value of ``/grasp/cable_tension`` for the same stamp (NaN when
    it cannot hold): the verdict is the stamped source of the tension. ``object_keys``: the
    identity of the object analysed (``object_revision``, ``object_id``), after ``mass_kg``."""
    st = DiagnosticStatus(level=LEVELS[result.level], name=STATUS_NAME, message=result.reason, hardware_id=object_name)
    t = result.tension
    values = [
        ("holds", bool(result.holds)),
        ("reason_code", result.reason_code.value),
        ("cone_decided", result.cone_decided),
        ("solver", result.solver),
        ("pyramid_reason_code", "" if result.pyramid_reason_code is None else result.pyramid_reason_code.value),
        ("equilibrium", bool(result.equilibrium is not None and result.equilibrium.feasible)),
        ("force_closure", bool(result.force_closure)),
        ("force_closure_margin", float(result.force_closure_margin)),
        ("epsilon", float("nan") if result.epsilon is None else float(result.epsilon)),
        ("contacts", len(result.contacts)),
        ("cable_tension_N", outputs.tension_N if outputs is not None else
         (float("nan") if t is None else float(t.total_N))),
        ("required_cable_tension_N", outputs.required_tension_N if outputs is not None else
         (float("nan") if t is None else float(t.total_N))),
        ("cable_tension_ratio", float("nan") if t is None else float(t.ratio)),
        ("object", object_name),
        ("mass_kg", float(mass)),
        *object_keys,
        ("solve_time_ms", 1e3 * float(solve_time_s)),
    ]
    normal, tension = finger_loads(result)
    values += [(f"normal_force_{f}_N", v) for f, v in normal.items()]
    values += [(f"cable_tension_{f}_N", v) for f, v in tension.items()]
    st.values = [key_value(k, v) for k, v in values]
    return DiagnosticArray(header=header, status=[st])


def overlap_verdict_msg(header: Header, reason: str, contacts: int, depth_m: float, object_name: str,
                        mass: float, object_keys: Sequence[tuple[str, object]] = ()) -> DiagnosticArray:
    """The ERROR verdict of an object that overlaps the open hand (``reason_code``
    :data:`OVERLAP_REASON_CODE`): no forces were computed; ``overlap_depth_m`` is the deepest
    contact's depth, m."""
    st = DiagnosticStatus(level=DiagnosticStatus.ERROR, name=STATUS_NAME, message=reason, hardware_id=object_name)
    st.values = [key_value(k, v) for k, v in (
        ("holds", False), ("reason_code", OVERLAP_REASON_CODE), ("equilibrium", False),
        ("force_closure", False), ("contacts", int(contacts)), ("overlap_depth_m", float(depth_m)),
        ("object", object_name), ("mass_kg", float(mass)), *object_keys)]
    return DiagnosticArray(header=header, status=[st])


def unsynchronised_verdict_msg(header: Header, reason: str, contacts: int,
                               object_keys: Sequence[tuple[str, object]] = ()) -> DiagnosticArray:
    """The ERROR verdict of a node that cannot get the object owner's current object
    (``reason_code`` :data:`UNSYNCHRONISED_REASON_CODE`, message ``reason``): nothing was
    analysed; ``object_keys`` name the last object this node had (not used)."""
    st = DiagnosticStatus(level=DiagnosticStatus.ERROR, name=STATUS_NAME, message=reason)
    st.values = [key_value(k, v) for k, v in (
        ("holds", False), ("reason_code", UNSYNCHRONISED_REASON_CODE), ("equilibrium", False),
        ("force_closure", False), ("contacts", int(contacts)), ("cable_tension_N", float("nan")), *object_keys)]
    return DiagnosticArray(header=header, status=[st])
