"""The object a node works on: from parameters, replaced by /grasp/object and /grasp/object_pose.

Shared by contact_node and grasp_node so both see the same object the same way.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from geometry_msgs.msg import PoseStamped
from shape_msgs.msg import Mesh

from handgrasp_ros import topics
from rcl_interfaces.msg import SetParametersResult

from handgrasp_ros.exceptions import HandgraspError, ObjectError
from handgrasp_ros.nodes.input_limits import MAX_MESH_TRIANGLES, MAX_OBJECT_EXTENT_M, WORKSPACE_RADIUS_M
from handgrasp_ros.nodes.object_params import (
    OBJECT_PARAMETERS,
    declare_object_parameters,
    object_from_parameters,
    spec_from_values,
)
from handgrasp_ros.nodes.qos import input_qos
from handgrasp_ros.objects import GraspObject, from_arrays, load_object


def pose_from_msg(msg: PoseStamped) -> np.ndarray:
    """T_palm_object (4x4) of a PoseStamped; raises ObjectError on a bad frame or values."""
    if msg.header.frame_id != topics.PALM_FRAME:
        raise ObjectError(f"object pose frame {msg.header.frame_id!r} is not {topics.PALM_FRAME!r}")
    p, o = msg.pose.position, msg.pose.orientation
    t = np.array([p.x, p.y, p.z], dtype=float)
    q = np.array([o.w, o.x, o.y, o.z], dtype=float)
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise ObjectError("object pose contains NaN or inf")
    if np.any(np.abs(t) > WORKSPACE_RADIUS_M) or float(np.linalg.norm(t)) > WORKSPACE_RADIUS_M:
        raise ObjectError(f"object pose position {t.tolist()} m is farther than {WORKSPACE_RADIUS_M} m from the palm "
                          f"(bound WORKSPACE_RADIUS_M: the hand reaches ~0.2 m)")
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


def mesh_arrays(msg: Mesh, max_triangles: int = MAX_MESH_TRIANGLES) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) m, triangles (m, 3) indices) of a shape_msgs/Mesh.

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


class ObjectInput:
    """The current object of a node and a version number that changes with it.

    Declares the shared object parameters on ``node`` and ``max_mesh_triangles`` (a received
    mesh with more triangles is refused with the reason; the old object keeps serving);
    :meth:`on_mesh` and :meth:`on_pose` raise :class:`ObjectError` for bad messages (the node
    drops them with the reason).
    Setting the object parameters at run time (``ros2 param set``, or the
    SetParametersAtomically service for several at once) loads the new object; a spec that
    does not load is refused with the reason, and the old object stays.
    """

    def __init__(self, node, on_change: Callable[[GraspObject | None], None] | None = None) -> None:
        self._node = node
        self._on_change = on_change
        declare_object_parameters(node)
        if not node.has_parameter("max_mesh_triangles"):
            node.declare_parameter("max_mesh_triangles", MAX_MESH_TRIANGLES)
        self.obj: GraspObject | None = object_from_parameters(node)
        self.version = 0
        node.add_on_set_parameters_callback(self._on_set_parameters)

    def subscribe(self, bad) -> None:
        """Subscribe ``/grasp/object`` and ``/grasp/object_pose``; a bad message is dropped via ``bad``
        (a :class:`~handgrasp_ros.nodes.bad_input.BadInputLog`) with its reason."""

        def guarded(kind: str, handler):
            def callback(msg) -> None:
                try:
                    handler(msg)
                except HandgraspError as e:
                    bad.drop(kind, str(e))

            return callback

        name = self._node.get_name()
        self._node.create_subscription(Mesh, topics.OBJECT_MESH, guarded("object mesh", self.on_mesh),
                                       input_qos(name, topics.OBJECT_MESH))
        self._node.create_subscription(PoseStamped, topics.OBJECT_POSE, guarded("object pose", self.on_pose),
                                       input_qos(name, topics.OBJECT_POSE))

    def _changed(self, obj: GraspObject | None) -> GraspObject | None:
        self.obj = obj
        self.version += 1
        if self._on_change is not None:
            self._on_change(obj)
        return obj

    def _on_set_parameters(self, params) -> SetParametersResult:
        changes = {p.name: p.value for p in params if p.name in OBJECT_PARAMETERS}
        if not changes:
            return SetParametersResult(successful=True)
        values = {name: self._node.get_parameter(name).value for name in OBJECT_PARAMETERS}
        values.update(changes)
        try:
            spec = spec_from_values(values)
            obj = load_object(spec) if spec is not None else None
        except HandgraspError as e:
            return SetParametersResult(successful=False, reason=str(e))
        self._changed(obj)
        return SetParametersResult(successful=True)

    def on_mesh(self, msg: Mesh) -> GraspObject:
        v, t = mesh_arrays(msg, int(self._node.get_parameter("max_mesh_triangles").value))
        mass = float(self._node.get_parameter("mass").value) or None
        pose = self.obj.pose if self.obj is not None else np.eye(4)
        return self._changed(from_arrays(v, t, mass=mass, density=float(self._node.get_parameter("density").value),
                                         pose=pose, name="grasp_object"))

    def on_pose(self, msg: PoseStamped) -> GraspObject:
        T = pose_from_msg(msg)
        if self.obj is None:
            raise ObjectError("an object pose arrived before any object")
        return self._changed(self.obj.with_pose(T))
