"""The hand's joint tree read straight from its URDF: joint frames and point velocities per
unit fold, in numpy, without Pinocchio.

The grasp analysis needs only ``v_p = sum_k (dtheta_k/ds) w_k x (p - o_k)`` (the velocity of a
point fixed to a finger link per unit fold; ``o_k``, ``w_k``: origin and axis of joint ``k`` in
the palm frame), so grasp_node and contact_node need not load Pinocchio (~24 MB resident per
process). Pinocchio stays the reference for FK, Jacobians and IK
(:class:`~handgrasp_ros.kinematics.model.HandKinematics`); the tests check this chain against it.
Every joint is free (the URDF's ``<mimic>`` tags are ignored, as in the 14-DOF model).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from handgrasp_ros.exceptions import UrdfError


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: ``R = Rz(y) Ry(p) Rx(r)``."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _axis_angle_matrix(a: np.ndarray, theta: float) -> np.ndarray:
    """Rodrigues: ``R = I + sin(theta) [a]x + (1 - cos(theta)) [a]x^2`` for a unit axis a."""
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * (K @ K)


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    p: np.ndarray  # origin xyz in the parent link frame, m
    R: np.ndarray  # origin rotation, parent <- joint
    axis: np.ndarray  # unit axis, joint frame


class JointChain:
    """The URDF's joint tree (parent link -> child link), for joint frames at given angles."""

    def __init__(self, urdf: str) -> None:
        try:
            root = ET.fromstring(urdf)
        except ET.ParseError as e:
            raise UrdfError(f"the URDF is not valid XML: {e}") from None
        self._by_child: dict[str, _Joint] = {}
        for j in root.findall("joint"):
            origin = j.find("origin")
            xyz = [float(x) for x in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
            rpy = [float(x) for x in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
            ax = j.find("axis")
            a = np.array([float(x) for x in (ax.get("xyz", "1 0 0") if ax is not None else "1 0 0").split()])
            parent, child = j.find("parent"), j.find("child")
            if parent is None or child is None:
                raise UrdfError(f"URDF joint {j.get('name')!r} lacks a parent or a child link")
            self._by_child[child.get("link")] = _Joint(
                j.get("name"), j.get("type"), parent.get("link"), child.get("link"),
                np.array(xyz), _rpy_matrix(*rpy), a / np.linalg.norm(a))
        self.joint_names = frozenset(j.name for j in self._by_child.values())

    def _chain(self, link: str) -> list[_Joint]:
        out = []
        while link in self._by_child:
            j = self._by_child[link]
            out.append(j)
            link = j.parent
        return out[::-1]

    def joint_frames(self, link: str, angles: Mapping[str, float]) -> tuple[list[tuple[str, np.ndarray, np.ndarray]], np.ndarray, np.ndarray]:
        """Along the chain root -> ``link`` at joint ``angles`` (rad, by name; missing = 0):
        per moving joint ``(name, o, w)`` (origin and unit axis, root frame), and the pose
        ``(p, R)`` of ``link`` in the root frame."""
        p, R = np.zeros(3), np.eye(3)
        frames = []
        for j in self._chain(link):
            p = p + R @ j.p
            R = R @ j.R
            if j.kind in ("revolute", "continuous"):
                frames.append((j.name, p, R @ j.axis))
                R = R @ _axis_angle_matrix(j.axis, float(angles.get(j.name, 0.0)))
            elif j.kind != "fixed":
                raise UrdfError(f"URDF joint {j.name!r} is {j.kind}: only revolute, continuous and fixed joints are supported")
        return frames, p, R

    def point_velocity(self, link: str, point: np.ndarray, angles: Mapping[str, float],
                       rates: Mapping[str, float]) -> np.ndarray:
        """(3,) velocity of a point fixed to ``link`` (root frame) for joint rates (per joint
        name; others 0): ``v = sum_k rate_k w_k x (p - o_k)``."""
        frames, _, _ = self.joint_frames(link, angles)
        v = np.zeros(3)
        for name, o, w in frames:
            r = rates.get(name)
            if r:
                v += r * np.cross(w, point - o)
        return v
