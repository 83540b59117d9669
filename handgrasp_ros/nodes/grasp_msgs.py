"""Grasp results -> ROS messages: wrenches, the verdict (DiagnosticArray), RViz markers.

Conversions only: the numbers come from :func:`handgrasp_ros.grasp.analyse_grasp`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Vector3, WrenchStamped
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp import GraspResult
from handgrasp_ros.grasp.contact_frame import contact_basis

LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}
STATUS_NAME = "handgrasp_ros: grasp"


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


def _kv(key: str, value) -> KeyValue:
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = "nan" if math.isnan(value) else f"{value:.9g}"
    else:
        text = str(value)
    return KeyValue(key=key, value=text)


def verdict_msg(result: GraspResult, header: Header, object_name: str, mass: float, solve_time_s: float,
                outputs: ResultOutputs | None = None) -> DiagnosticArray:
    """The verdict: level OK (holds + force closure) / WARN (holds only) / ERROR, the reason, key-values.

    ``cable_tension_N`` is the value of ``/grasp/cable_tension`` for the same stamp (NaN when
    it cannot hold): the verdict is the stamped source of the tension."""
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
        ("solve_time_ms", 1e3 * float(solve_time_s)),
    ]
    normal: dict[str, float] = {}
    for cf in result.forces:
        normal[cf.finger] = normal.get(cf.finger, 0.0) + float(cf.normal_N)
    values += [(f"normal_force_{f}_N", v) for f, v in normal.items()]
    if t is not None:
        values += [(f"cable_tension_{f}_N", float(v)) for f, v in t.tensions_N.items()]
    st.values = [_kv(k, v) for k, v in values]
    return DiagnosticArray(header=header, status=[st])


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _pt(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def markers_msg(contacts: Sequence[Contact], forces: Sequence[np.ndarray], mu: float, header: Header,
                force_scale_m_per_N: float = 0.01, normal_length_m: float = 0.02, cone_height_m: float = 0.015,
                cone_edges: int = 8) -> MarkerArray:
    """Contacts (spheres), inward normals, friction cones (line lists) and forces (arrows, scaled)."""
    out = MarkerArray()
    out.markers.append(Marker(header=header, ns="grasp", id=0, action=Marker.DELETEALL))
    pts = Marker(header=header, ns="contacts", id=0, type=Marker.SPHERE_LIST, action=Marker.ADD)
    pts.scale = Vector3(x=0.004, y=0.004, z=0.004)
    pts.color = _color(1.0, 0.8, 0.0)
    pts.pose.orientation.w = 1.0
    pts.points = [_pt(c.point) for c in contacts]
    out.markers.append(pts)
    cones = Marker(header=header, ns="cones", id=0, type=Marker.LINE_LIST, action=Marker.ADD)
    cones.scale.x = 0.0005
    cones.color = _color(0.2, 0.6, 1.0, 0.8)
    cones.pose.orientation.w = 1.0
    for k, (c, f) in enumerate(zip(contacts, forces)):
        p = np.asarray(c.point, dtype=float)
        n = np.asarray(c.normal, dtype=float)
        normal = Marker(header=header, ns="normals", id=k, type=Marker.ARROW, action=Marker.ADD)
        normal.points = [_pt(p - normal_length_m * n), _pt(p)]
        normal.scale = Vector3(x=0.001, y=0.002, z=0.003)
        normal.color = _color(0.1, 0.9, 0.1)
        normal.pose.orientation.w = 1.0
        out.markers.append(normal)
        force = Marker(header=header, ns="forces", id=k, type=Marker.ARROW, action=Marker.ADD)
        force.points = [_pt(p - force_scale_m_per_N * np.asarray(f)), _pt(p)]
        force.scale = Vector3(x=0.0015, y=0.003, z=0.004)
        force.color = _color(0.9, 0.1, 0.1)
        force.pose.orientation.w = 1.0
        out.markers.append(force)
        # Cone of half-angle atan(mu) about the inward normal, apex at the contact, opening outward.
        B = contact_basis(n)
        r = mu * cone_height_m
        for j in range(cone_edges):
            a = 2.0 * math.pi * j / cone_edges
            edge = p - cone_height_m * B[:, 0] + r * (math.cos(a) * B[:, 1] + math.sin(a) * B[:, 2])
            cones.points += [_pt(p), _pt(edge)]
    out.markers.append(cones)
    return out


def zero_wrenches(fingers: Sequence[str]) -> Mapping[str, np.ndarray]:
    return {f: np.zeros(6) for f in fingers}
