"""The object a node works on: from parameters, replaced by /grasp/object and /grasp/object_pose.

Node plumbing (subscriptions, the owner's parameter events and GetParameters service); the
messages are read and checked by :mod:`handgrasp_ros.ros.object_msgs`.

Shared by contact_node, grasp_node and rerun_node so all see the same object the same way.
One node owns the object parameters (contact_node: the object it closes the hand on); the
others follow it (``object_source``, default ``/contact_node``): they start from the same
shared values (``/**:`` section of config/handgrasp.yaml), copy the owner's values once it is
up (its GetParameters service) and every later change (its ``/parameter_events``), and refuse
a direct change of their own object parameters with the reason. Mass, centroid and shape are
then computed by the same loader from the same values in every node.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import ParameterEvent
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import qos_profile_parameter_events
from shape_msgs.msg import Mesh

from handgrasp_ros import topics
from handgrasp_ros.exceptions import HandgraspError, ObjectError
from handgrasp_ros.nodes.object_params import OBJECT_PARAMETERS, OBJECT_PARAMS, object_from_parameters, spec_from_values
from handgrasp_ros.nodes.parameters import OBJECT_SOURCE, Param, ParameterSet
from handgrasp_ros.nodes.qos import input_qos
from handgrasp_ros.objects import GraspObject, from_arrays, load_object
from handgrasp_ros.ros.input_limits import MAX_MESH_TRIANGLES
from handgrasp_ros.ros.object_msgs import mesh_arrays, object_pose_from_msg

#: seconds after which an unanswered start-up copy request to the object's owner is sent again
SYNC_RESEND_S = 2.0

#: Received meshes beyond this are refused (issue 18: a 200,000-triangle mesh kept contact_node's
#: first-contact search busy for minutes); a run-time parameter of every node that takes objects.
MAX_MESH_TRIANGLES_PARAM = Param("max_mesh_triangles", MAX_MESH_TRIANGLES,
                                 "largest /grasp/object mesh accepted, triangles", low=4, high=1_000_000)


class ObjectInput:
    """The current object of a node and a version number that changes with it.

    Declares the shared object parameters in ``params``. ``owner``: this node owns them
    (writable at run time: a spec that does not load is refused with the reason and the old
    object stays) and ``max_mesh_triangles`` (a received mesh with more triangles is refused
    with the reason; the old object keeps serving); otherwise the node also declares ``object_source`` and follows that node's
    object parameters (see the module doc). :meth:`on_mesh` and :meth:`on_pose` raise
    :class:`ObjectError` for bad messages (the node drops them with the reason).
    """

    def __init__(self, node, params: ParameterSet, on_change: Callable[[GraspObject | None], None] | None = None,
                 *, owner: bool = True) -> None:
        self._node = node
        self._params = params
        self._on_change = on_change
        self.source = ""
        if not owner:
            params.add(OBJECT_SOURCE)
            self.source = str(params["object_source"])
        why = f"the object is owned by {self.source}: set it there (object_source)" if self.source else ""
        for p in OBJECT_PARAMS:
            params.add(dataclasses.replace(p, read_only=why) if why else p)
        params.add(MAX_MESH_TRIANGLES_PARAM)
        self.obj: GraspObject | None = object_from_parameters(node)
        self.version = 0
        self.mirrored = 0
        params.on_change(OBJECT_PARAMETERS, self._prepare)
        if self.source:
            self._events_seen = 0
            node.create_subscription(ParameterEvent, "/parameter_events", self._on_parameter_event,
                                     qos_profile_parameter_events)
            self._client = node.create_client(GetParameters, f"{self.source}/get_parameters")
            self._sync_sent: float | None = None
            self._sync_timer = node.create_timer(0.25, self._sync_once)

    # ------------------------------------------------------------------ following the owner
    def _mirror(self, values: dict[str, Any], what: str) -> None:
        values = {k: v for k, v in values.items() if k in OBJECT_PARAMETERS and v is not None}
        if not values:
            return
        current = self._params.values()
        if all(current.get(k) == (list(v) if isinstance(v, (list, tuple)) else v) for k, v in values.items()):
            return
        result = self._params.set_internal({k: (list(v) if isinstance(v, (list, tuple)) else v)
                                            for k, v in values.items()})
        if result.successful:
            self.mirrored += 1
            self._node.get_logger().info(f"object from {self.source} ({what}): {self.obj!r}")
        else:
            self._node.get_logger().warning(f"object from {self.source} ({what}) refused: {result.reason}")

    def _on_parameter_event(self, msg: ParameterEvent) -> None:
        if msg.node != self.source:
            return
        self._events_seen += 1
        self._mirror({p.name: parameter_value_to_python(p.value)
                      for p in list(msg.new_parameters) + list(msg.changed_parameters)}, "parameter event")

    def _sync_once(self) -> None:
        """Once the owner's GetParameters service is up: copy its object parameters (a later
        parameter event, if one came first, is newer and wins). The service showing in the graph
        does not mean the owner has matched this client yet, and a request sent before that is
        lost: an unanswered request is sent again every :data:`SYNC_RESEND_S` s until one is
        answered."""
        now = time.monotonic()
        if self._sync_sent is not None and now - self._sync_sent < SYNC_RESEND_S:
            return
        if not self._client.service_is_ready():
            return
        self._sync_sent = now
        events_before = self._events_seen
        names = list(OBJECT_PARAMETERS)
        future = self._client.call_async(GetParameters.Request(names=names))

        def done(fut) -> None:
            if fut.result() is None:
                return
            self._sync_timer.cancel()
            if self._events_seen != events_before:
                return
            self._mirror({n: parameter_value_to_python(v) for n, v in zip(names, fut.result().values)},
                         "start-up copy")

        future.add_done_callback(done)

    # ------------------------------------------------------------------ inputs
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

    def _prepare(self, values: dict[str, Any], changed: set[str]):
        """Load the object of the new values (raises ObjectError to refuse them)."""
        spec = spec_from_values(values)
        obj = load_object(spec) if spec is not None else None
        return lambda: self._changed(obj)

    def on_mesh(self, msg: Mesh) -> GraspObject:
        v, t = mesh_arrays(msg, int(self._node.get_parameter("max_mesh_triangles").value))
        mass = float(self._node.get_parameter("mass").value) or None
        pose = self.obj.pose if self.obj is not None else np.eye(4)
        return self._changed(from_arrays(v, t, mass=mass, density=float(self._node.get_parameter("density").value),
                                         pose=pose, name="grasp_object"))

    def on_pose(self, msg: PoseStamped) -> GraspObject:
        T = object_pose_from_msg(msg)
        if self.obj is None:
            raise ObjectError("an object pose arrived before any object")
        return self._changed(self.obj.with_pose(T))
