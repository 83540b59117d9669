"""Rotations and poses, one convention for the whole package.

* A quaternion inside the package is ``(w, x, y, z)`` (Hamilton, unit, rotating palm <- frame);
  ROS messages (``geometry_msgs/Quaternion``) and Rerun order it ``(x, y, z, w)``:
  :func:`quat_to_xyzw` / :func:`quat_from_xyzw` convert at those borders only.
* Roll-pitch-yaw is URDF's fixed-axis convention, ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (rad).
* A pose is either ``(p, q)`` (position in m and a quaternion) or a 4x4 homogeneous matrix
  ``T`` with ``T[:3, :3] = R`` and ``T[:3, 3] = p``.

The scalar functions work on plain floats (the first-contact search calls them in its inner
loop, where numpy's per-call overhead dominates); :func:`quaternions_xyzw` is the vectorised
form for many matrices at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

Quat = tuple[float, float, float, float]
Vec = tuple[float, float, float]

def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a b (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_rotate(q: Quat, v: Sequence[float]) -> Vec:
    """R(q) v, via v' = v + 2 w (u x v) + 2 u x (u x v) with q = (w, u)."""
    w, x, y, z = q
    vx, vy, vz = v
    cx = y * vz - z * vy
    cy = z * vx - x * vz
    cz = x * vy - y * vx
    return (
        vx + 2.0 * (w * cx + y * cz - z * cy),
        vy + 2.0 * (w * cy + z * cx - x * cz),
        vz + 2.0 * (w * cz + x * cy - y * cx),
    )


def quat_axis_angle(axis: Sequence[float], angle: float) -> Quat:
    """Rotation by ``angle`` (rad) about the unit ``axis``."""
    h = 0.5 * angle
    s = math.sin(h)
    return (math.cos(h), axis[0] * s, axis[1] * s, axis[2] * s)


def quat_from_rpy(rpy: Sequence[float]) -> Quat:
    """URDF roll-pitch-yaw, R = Rz(y) Ry(p) Rx(r)."""
    r, p, y = rpy
    return quat_mul(quat_axis_angle((0.0, 0.0, 1.0), y),
                    quat_mul(quat_axis_angle((0.0, 1.0, 0.0), p), quat_axis_angle((1.0, 0.0, 0.0), r)))


def quat_from_matrix(R: np.ndarray) -> Quat:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    m = np.asarray(R, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = ((m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s)
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)  # type: ignore[return-value]


def quat_to_matrix(q: Quat, out: np.ndarray | None = None) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion ``(w, x, y, z)``.

    ``out``: a (3, 3) float array to write it into instead of a new one (the contact scene
    places every link's collision objects per query, ``ContactScene.place_link``).
    """
    w, x, y, z = q
    e = (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
         2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
         2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))
    if out is None:
        return np.array(e).reshape(3, 3)
    out.flat[:] = e
    return out


def pose_matrix(p: Sequence[float], q: Quat) -> np.ndarray:
    """4x4 homogeneous matrix of a pose (p, q)."""
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(q)
    T[:3, 3] = p
    return T


def rpy_to_matrix(rpy: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw to a rotation matrix, R = Rz(y) Ry(p) Rx(r)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rpy_from_matrix(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (rad) of a rotation matrix, ``R = Rz(y) Ry(p) Rx(r)``."""
    p = math.asin(max(-1.0, min(1.0, -float(R[2, 0]))))
    if abs(math.cos(p)) > 1e-9:
        r = math.atan2(float(R[2, 1]), float(R[2, 2]))
        y = math.atan2(float(R[1, 0]), float(R[0, 0]))
    else:  # gimbal lock: put the whole turn in roll
        r = math.atan2(-float(R[1, 2]), float(R[1, 1]))
        y = 0.0
    return (r, p, y)


def quat_to_xyzw(q: Quat) -> tuple[float, float, float, float]:
    """ROS / Rerun order ``(x, y, z, w)`` of a package quaternion ``(w, x, y, z)``."""
    w, x, y, z = q
    return (float(x), float(y), float(z), float(w))


def quat_from_xyzw(x: float, y: float, z: float, w: float) -> Quat:
    """Unit package quaternion ``(w, x, y, z)`` of a ROS-ordered one; ValueError when it is not
    finite or has (near) zero norm."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"quaternion (x, y, z, w) = {(x, y, z, w)} is not finite or has zero norm")
    return (w / n, x / n, y / n, z / n)


def quaternions_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotation matrices (..., 3, 3), vectorised (Shepperd)."""
    R = np.asarray(R, dtype=float)
    shp = R.shape[:-2]
    R = R.reshape(-1, 3, 3)
    m00, m11, m22 = R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]
    tr = m00 + m11 + m22
    # candidate squared magnitudes 4w^2, 4x^2, 4y^2, 4z^2
    cand = np.stack([1 + tr, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], axis=1)
    k = np.argmax(cand, axis=1)
    s = np.sqrt(np.maximum(cand[np.arange(len(R)), k], 1e-300)) * 2.0  # 4 * |component|
    r = R
    w = np.where(k == 0, 0.25 * s, np.where(k == 1, (r[:, 2, 1] - r[:, 1, 2]) / s,
                 np.where(k == 2, (r[:, 0, 2] - r[:, 2, 0]) / s, (r[:, 1, 0] - r[:, 0, 1]) / s)))
    x = np.where(k == 0, (r[:, 2, 1] - r[:, 1, 2]) / s, np.where(k == 1, 0.25 * s,
                 np.where(k == 2, (r[:, 0, 1] + r[:, 1, 0]) / s, (r[:, 0, 2] + r[:, 2, 0]) / s)))
    y = np.where(k == 0, (r[:, 0, 2] - r[:, 2, 0]) / s, np.where(k == 1, (r[:, 0, 1] + r[:, 1, 0]) / s,
                 np.where(k == 2, 0.25 * s, (r[:, 1, 2] + r[:, 2, 1]) / s)))
    z = np.where(k == 0, (r[:, 1, 0] - r[:, 0, 1]) / s, np.where(k == 1, (r[:, 0, 2] + r[:, 2, 0]) / s,
                 np.where(k == 2, (r[:, 1, 2] + r[:, 2, 1]) / s, 0.25 * s)))
    q = np.stack([x, y, z, w], axis=1)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q.reshape(shp + (4,))
