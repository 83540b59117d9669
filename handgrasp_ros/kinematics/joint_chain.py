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
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from handgrasp_ros.exceptions import UrdfError


def _rpy_matrix(r: float, p: float, y: float) -> tuple:
    """URDF's fixed-axis roll-pitch-yaw ``R = Rz(y) Ry(p) Rx(r)``, row-major as 9 floats."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


def _mm(A: tuple, B: tuple) -> tuple:
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return (a0 * b0 + a1 * b3 + a2 * b6, a0 * b1 + a1 * b4 + a2 * b7, a0 * b2 + a1 * b5 + a2 * b8,
            a3 * b0 + a4 * b3 + a5 * b6, a3 * b1 + a4 * b4 + a5 * b7, a3 * b2 + a4 * b5 + a5 * b8,
            a6 * b0 + a7 * b3 + a8 * b6, a6 * b1 + a7 * b4 + a8 * b7, a6 * b2 + a7 * b5 + a8 * b8)


def _rodrigues(M1: tuple, M2: tuple, M3: tuple, sn: float, u: float) -> tuple:
    """``M1 + sn M2 + u M3`` (9 floats)."""
    return tuple([a + sn * b + u * c for a, b, c in zip(M1, M2, M3)])


def _mv(A: tuple, v) -> tuple:
    return (A[0] * v[0] + A[1] * v[1] + A[2] * v[2], A[3] * v[0] + A[4] * v[1] + A[5] * v[2],
            A[6] * v[0] + A[7] * v[1] + A[8] * v[2])


_I3 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    p: tuple  # origin xyz in the parent link frame, m
    b: tuple  # the unit axis in the parent link frame: R a
    # Rodrigues after the origin rotation R (parent <- joint, 9 floats, row-major; _I3 itself when
    # the identity): R Rot_a(theta) = M1 + sin(theta) M2 + (1 - cos(theta)) M3, M1 = R
    M1: tuple
    M2: tuple
    M3: tuple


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
            a = (a / np.linalg.norm(a)).tolist()
            K = (0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
            R = _rpy_matrix(*rpy)
            self._by_child[child.get("link")] = _Joint(
                j.get("name"), j.get("type"), parent.get("link"), child.get("link"), tuple(xyz),
                _mv(R, a), _I3 if R == _I3 else R, _mm(R, K), _mm(R, _mm(K, K)))
        self.joint_names = frozenset(j.name for j in self._by_child.values())
        self._chains: dict[str, list[_Joint]] = {}

    def _chain(self, link: str) -> list[_Joint]:
        out = self._chains.get(link)
        if out is None:
            out, at = [], link
            while at in self._by_child:
                j = self._by_child[at]
                out.append(j)
                at = j.parent
            out = self._chains[link] = out[::-1]
        return out

    def joint_frames(self, link: str, angles: Mapping[str, float],
                     pose: bool = True) -> tuple[list[tuple[str, tuple, tuple]], tuple, tuple | None]:
        """Along the chain root -> ``link`` at joint ``angles`` (rad, by name; missing = 0):
        per moving joint ``(name, o, w)`` (origin and unit axis, root frame, 3 floats each),
        and the pose ``(p, R)`` of ``link`` in the root frame (R: 9 floats, row-major; None
        with ``pose=False``, which skips the last joint's rotation when it is not needed)."""
        p: tuple = (0.0, 0.0, 0.0)
        R: tuple = _I3
        frames = []
        chain = self._chain(link)
        last = len(chain) - 1
        for i, j in enumerate(chain):
            d = _mv(R, j.p)
            p = (p[0] + d[0], p[1] + d[1], p[2] + d[2])
            if j.kind in ("revolute", "continuous"):
                frames.append((j.name, p, _mv(R, j.b)))
                if i == last and not pose:
                    return frames, p, None
                theta = float(angles.get(j.name, 0.0))
                R = _mm(R, _rodrigues(j.M1, j.M2, j.M3, math.sin(theta), 1.0 - math.cos(theta)))
            elif j.kind == "fixed":
                if j.M1 is not _I3:
                    R = _mm(R, j.M1)
            else:
                raise UrdfError(f"URDF joint {j.name!r} is {j.kind}: only revolute, continuous and fixed joints are supported")
        return frames, p, R

    @staticmethod
    def point_velocity(frames: list[tuple[str, tuple, tuple]], point, rates: Mapping[str, float]) -> np.ndarray:
        """(3,) velocity of a point (root frame) fixed to the link whose chain ``frames`` are
        (:meth:`joint_frames`), for joint rates (per joint name; others 0):
        ``v = sum_k rate_k w_k x (p - o_k)``."""
        px, py, pz = (float(x) for x in point)
        vx = vy = vz = 0.0
        for name, o, w in frames:
            r = rates.get(name)
            if r:
                dx, dy, dz = px - o[0], py - o[1], pz - o[2]
                vx += r * (w[1] * dz - w[2] * dy)
                vy += r * (w[2] * dx - w[0] * dz)
                vz += r * (w[0] * dy - w[1] * dx)
        return np.array([vx, vy, vz])
