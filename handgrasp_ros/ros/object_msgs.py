"""``/grasp/object`` (shape_msgs/Mesh) and ``/grasp/object_pose`` (geometry_msgs/PoseStamped) read
and checked against the bounds of :mod:`~handgrasp_ros.ros.input_limits`.

Both raise :class:`~handgrasp_ros.exceptions.ObjectError` with the reason; the node
(:class:`~handgrasp_ros.nodes.object_input.ObjectInput`) drops such a message and keeps its object.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import PoseStamped
from shape_msgs.msg import Mesh

from handgrasp_ros import topics
from handgrasp_ros.exceptions import ObjectError
from handgrasp_ros.ros.input_limits import MAX_MESH_TRIANGLES, MAX_OBJECT_EXTENT_M, WORKSPACE_RADIUS_M
from handgrasp_ros.ros.pose_msg import pose_from_msg


def object_pose_from_msg(msg: PoseStamped) -> np.ndarray:
    """T_palm_object (4x4, m) of a PoseStamped; raises ObjectError on a frame other than
    ``palm``, a value that is not finite, a position beyond :data:`WORKSPACE_RADIUS_M` or a
    zero quaternion."""
    if msg.header.frame_id != topics.PALM_FRAME:
        raise ObjectError(f"object pose frame {msg.header.frame_id!r} is not {topics.PALM_FRAME!r}")
    p, o = msg.pose.position, msg.pose.orientation
    if not all(math.isfinite(v) for v in (p.x, p.y, p.z, o.x, o.y, o.z, o.w)):
        raise ObjectError("object pose contains NaN or inf")
    t = np.array([p.x, p.y, p.z], dtype=float)
    if np.any(np.abs(t) > WORKSPACE_RADIUS_M) or float(np.linalg.norm(t)) > WORKSPACE_RADIUS_M:
        raise ObjectError(f"object pose position {t.tolist()} m is farther than {WORKSPACE_RADIUS_M} m from the palm "
                          f"(bound WORKSPACE_RADIUS_M: the hand reaches ~0.2 m)")
    try:
        return pose_from_msg(msg.pose)
    except ValueError:
        raise ObjectError("object pose orientation is a zero quaternion") from None


def mesh_arrays(msg: Mesh, max_triangles: int = MAX_MESH_TRIANGLES) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) m, triangles (m, 3) indices) of a shape_msgs/Mesh (object frame).

    Raises ObjectError for more than ``max_triangles`` triangles (or more than 3 vertices per
    allowed triangle; checked before anything is converted), or vertex coordinates that are
    not finite or larger than :data:`MAX_OBJECT_EXTENT_M`.
    """
    nt, nv = len(msg.triangles), len(msg.vertices)
    if nt > max_triangles:
        raise ObjectError(f"object mesh of {nt} triangles: more than max_mesh_triangles = {max_triangles} "
                          f"(decimate it, or raise the parameter)")
    if nv > 3 * max_triangles:
        raise ObjectError(f"object mesh of {nv} vertices: more than 3 x max_mesh_triangles = {3 * max_triangles}")
    v = np.array([[p.x, p.y, p.z] for p in msg.vertices], dtype=float).reshape(-1, 3)
    t = np.array([list(tr.vertex_indices) for tr in msg.triangles], dtype=np.int64).reshape(-1, 3)
    if not np.all(np.isfinite(v)):
        raise ObjectError("object mesh vertices contain NaN or inf")
    if v.size and float(np.max(np.abs(v))) > MAX_OBJECT_EXTENT_M:
        raise ObjectError(f"object mesh vertex coordinate {float(np.max(np.abs(v))):.3g} m is larger than "
                          f"{MAX_OBJECT_EXTENT_M} m (bound MAX_OBJECT_EXTENT_M)")
    return v, t


