"""RViz markers of a grasp (``/grasp/markers``, visualization_msgs/MarkerArray), palm frame, m.

Contacts (spheres), inward normals (arrows), friction cones (line lists: the m edges of the
analysis' inscribed pyramid, ``friction_cone.drawn_edge_ends``) and contact forces (arrows,
``force_scale_m_per_N`` m per N).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp.contact_frame import contact_basis
from handgrasp_ros.grasp.friction_cone import drawn_edge_ends


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _pt(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def markers_msg(contacts: Sequence[Contact], forces: Sequence[np.ndarray], mu: float, header: Header,
                force_scale_m_per_N: float = 0.01, normal_length_m: float = 0.02, cone_height_m: float = 0.015,
                cone_facets: int = 8) -> MarkerArray:
    """Contacts (spheres), inward normals, friction cones (line lists) and forces (arrows, scaled).

    ``cone_facets``: the pyramid's facets m (the analysis' ``cone_facets``); each cone is drawn as
    its m edges from the contact point, ``cone_height_m`` high along the normal, opening away
    from the object like the force arrows (which end at the contact point).
    """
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
    ends = drawn_edge_ends([c.point for c in contacts], np.array([contact_basis(c.normal) for c in contacts]),
                           mu, cone_facets, cone_height_m, slant=False) if contacts else ()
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
        for edge in ends[k]:
            cones.points += [_pt(p), _pt(edge)]
    out.markers.append(cones)
    return out
