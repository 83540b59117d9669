"""The object a node works on: from parameters, replaced by /grasp/object and /grasp/object_pose.

Shared by contact_node and grasp_node so both see the same object the same way.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from shape_msgs.msg import Mesh

from handgrasp_ros import topics
from handgrasp_ros.exceptions import ObjectError
from handgrasp_ros.nodes.object_params import declare_object_parameters, object_from_parameters
from handgrasp_ros.objects import GraspObject, from_arrays


def pose_from_msg(msg: PoseStamped) -> np.ndarray:
    """T_palm_object (4x4) of a PoseStamped; raises ObjectError on a bad frame or values."""
    if msg.header.frame_id != topics.PALM_FRAME:
        raise ObjectError(f"object pose frame {msg.header.frame_id!r} is not {topics.PALM_FRAME!r}")
    p, o = msg.pose.position, msg.pose.orientation
    t = np.array([p.x, p.y, p.z], dtype=float)
    q = np.array([o.w, o.x, o.y, o.z], dtype=float)
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise ObjectError("object pose contains NaN or inf")
    n = float(np.linalg.norm(q))
    if n < 1e-9:
        raise ObjectError("object pose orientation is a zero quaternion")
    w, x, y, z = q / n
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = t
    return T


def mesh_arrays(msg: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) m, triangles (m, 3) indices) of a shape_msgs/Mesh."""
    v = np.array([[p.x, p.y, p.z] for p in msg.vertices], dtype=float).reshape(-1, 3)
    t = np.array([list(tr.vertex_indices) for tr in msg.triangles], dtype=np.int64).reshape(-1, 3)
    return v, t


class ObjectInput:
    """The current object of a node and a version number that changes with it.

    Declares the shared object parameters on ``node``; :meth:`on_mesh` and :meth:`on_pose`
    raise :class:`ObjectError` for bad messages (the node drops them with the reason).
    """

    def __init__(self, node) -> None:
        self._node = node
        declare_object_parameters(node)
        self.obj: GraspObject | None = object_from_parameters(node)
        self.version = 0

    def on_mesh(self, msg: Mesh) -> GraspObject:
        v, t = mesh_arrays(msg)
        mass = float(self._node.get_parameter("mass").value) or None
        pose = self.obj.pose if self.obj is not None else np.eye(4)
        self.obj = from_arrays(v, t, mass=mass, density=float(self._node.get_parameter("density").value),
                               pose=pose, name="grasp_object")
        self.version += 1
        return self.obj

    def on_pose(self, msg: PoseStamped) -> GraspObject:
        T = pose_from_msg(msg)
        if self.obj is None:
            raise ObjectError("an object pose arrived before any object")
        self.obj = self.obj.with_pose(T)
        self.version += 1
        return self.obj
