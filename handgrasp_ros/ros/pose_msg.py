"""4x4 homogeneous transforms <-> ``geometry_msgs/Pose`` (m; quaternion in ROS order x, y, z, w).

The package's quaternions are (w, x, y, z) (:mod:`handgrasp_ros.spatial`); the reorder to and
from the message's (x, y, z, w) happens here only, through :func:`~handgrasp_ros.spatial.quat_to_xyzw`
and :func:`~handgrasp_ros.spatial.quat_from_xyzw`.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Pose

from handgrasp_ros.spatial import pose_matrix, quat_from_matrix, quat_from_xyzw, quat_to_xyzw


def pose_msg(T: np.ndarray) -> Pose:
    """``geometry_msgs/Pose`` of a 4x4 transform ``T`` (e.g. ``T_palm_tip``, ``T_palm_object``; m).

    The quaternion is the unit one with ``w >= 0`` (q and -q are the same rotation; one sign,
    so equal poses give equal messages). Plain Python (Shepperd's method):
    ``pin.Quaternion(R).coeffs()`` leaked 80 B per call (kinematics_node grew 365 KiB per
    1,000 joint states).
    """
    q = quat_from_matrix(T[:3, :3])
    if q[0] < 0:
        q = (-q[0], -q[1], -q[2], -q[3])
    p = Pose()
    p.position.x, p.position.y, p.position.z = (float(v) for v in T[:3, 3])
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quat_to_xyzw(q)
    return p


def pose_from_msg(pose: Pose) -> np.ndarray:
    """The 4x4 transform of a ``geometry_msgs/Pose``; the quaternion is normalised.

    Raises :class:`ValueError` when a value is not finite or the quaternion has zero norm.
    """
    p, o = pose.position, pose.orientation
    t = np.array([p.x, p.y, p.z], dtype=float)
    if not np.all(np.isfinite(t)):
        raise ValueError(f"position {t.tolist()} is not finite")
    return pose_matrix(t, quat_from_xyzw(o.x, o.y, o.z, o.w))
