"""RViz markers of a grasp: the friction cones drawn are the analysis' pyramid with the configured facets."""

from __future__ import annotations

import math

import numpy as np
from std_msgs.msg import Header

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp.contact_frame import contact_basis
from handgrasp_ros.ros.markers import markers_msg


def _contacts():
    n1 = np.array([0.0, 0.6, -0.8])
    n2 = np.array([-1.0, 0.0, 0.0])
    return [Contact(point=np.array([0.01, 0.02, -0.03]), normal=n1, finger="thumb", link="thumb_distal"),
            Contact(point=np.array([0.05, -0.01, 0.0]), normal=n2, finger="index", link="index_distal")]


def test_cones_are_the_configured_pyramid_edges():
    mu, m, h = 0.4, 5, 0.015
    cs = _contacts()
    out = markers_msg(cs, [np.zeros(3)] * len(cs), mu, Header(frame_id="palm"), cone_height_m=h, cone_facets=m)
    cones = [mk for mk in out.markers if mk.ns == "cones"][0]
    pts = np.array([[p.x, p.y, p.z] for p in cones.points]).reshape(len(cs), m, 2, 3)
    for c, segs in zip(cs, pts):
        B = contact_basis(c.normal)
        for j, (apex, end) in enumerate(segs):
            np.testing.assert_allclose(apex, c.point, atol=1e-15)
            # p - end = h B e_j with e_j = (1, mu cos theta_j, mu sin theta_j): the pyramid edge the
            # force problems use, opening away from the object like the force arrows
            e = B.T @ (apex - end) / h
            th = 2.0 * math.pi * j / m
            np.testing.assert_allclose(e, [1.0, mu * math.cos(th), mu * math.sin(th)], atol=1e-12)
