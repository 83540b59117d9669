"""The object a node works on: one owner, followers that confirm every change with it.

Node plumbing (subscriptions, the owner's parameter events and GetParameters service); the
messages are read and checked by :mod:`handgrasp_ros.ros.object_msgs`.

Shared by contact_node, grasp_node, rerun_node and grasp_planner_node so all see the same
object. **One node owns the object** (contact_node: the object it closes the hand on); every
way of setting it goes through the owner:

* its object parameters (``ros2 param set /contact_node position ...``): the object is the
  parameters' again (a mesh received before is dropped);
* ``/grasp/object_pose`` (only the owner subscribes): the owner writes the pose into its
  ``position`` / ``orientation_rpy`` parameters, so its parameters always describe the object;
* ``/grasp/object`` (only the owner subscribes): the owner keeps the mesh, republishes it
  latched on ``<owner>/object_mesh`` and names it by its hash in ``object_mesh``; mass,
  density and pose stay the parameters'.

After each accepted change the owner counts ``object_revision`` up and sets ``object_id``, the
object's :meth:`~handgrasp_ros.objects.body.GraspObject.digest` (read-only parameters, set by
the node). The **followers** (``object_source``, default ``/contact_node``) never take a value
from a message: a ``/parameter_events`` message naming the owner (or a mesh on its
``object_mesh`` topic) only tells them to ask; they then read the owner's object parameters
and identity with its GetParameters service (at start-up too, and every :data:`POLL_S` s in
case an event was lost or the owner restarted), build the object from them with the same
loader, and take it only if its digest equals the owner's ``object_id``. A forged parameter
event therefore changes nothing; a follower that cannot build the owner's object (its mesh
not received, a file that differs here, an owner that does not answer) keeps no stale
object: :meth:`ObjectInput.state` says why, and grasp_node's verdict says so. Until the owner
has answered once, a follower uses its own start-up values (the shared ``/**:`` section of
config/handgrasp.yaml) with ``object_revision`` -1.

Trust: GetParameters is answered by whichever node holds the owner's name. Without DDS
security any program on the domain can start one or publish on any topic; SROS2 (access
control per node) is the way to keep strangers off a domain (README, "The object").
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import ParameterEvent, ParameterType
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import qos_profile_parameter_events
from shape_msgs.msg import Mesh

from handgrasp_ros import topics
from handgrasp_ros.exceptions import HandgraspError, ObjectError
from handgrasp_ros.nodes.object_params import OBJECT_PARAMETERS, OBJECT_PARAMS, spec_from_values
from handgrasp_ros.nodes.parameters import OBJECT_SOURCE, Param, ParameterSet
from handgrasp_ros.nodes.qos import LATCHED, input_qos
from handgrasp_ros.objects import GraspObject, from_arrays, load_object, pose_from_position_rpy
from handgrasp_ros.objects.body import mesh_digest
from handgrasp_ros.point_cloud import revisions_ahead
from handgrasp_ros.ros.input_limits import MAX_MESH_TRIANGLES
from handgrasp_ros.ros.object_msgs import mesh_arrays, object_pose_from_msg
from handgrasp_ros.spatial import rpy_from_matrix

#: s after which an unanswered request to the owner is sent again (a request sent before the
#: owner's service has matched this client is lost)
SYNC_RESEND_S = 2.0
#: s between two unprompted reads of the owner's object (a lost event, an owner restarted)
POLL_S = 1.0
#: s a follower's stage waits for the owner's answer to a change it announced, before it says
#: that it cannot get the object (grasp_node's verdict)
OBJECT_CHANGE_WAIT_S = 0.25
#: Received meshes kept by a follower, by hash (a forged mesh on the owner's topic cannot push
#: out the genuine one at once).
MESH_CACHE = 4
#: Name of the object a received mesh becomes.
MESH_OBJECT_NAME = "grasp_object"

_SET_BY_NODE = "set by the node: it names the object the node uses"

#: Received meshes beyond this are refused (issue 18: a 200,000-triangle mesh kept contact_node's
#: first-contact search busy for minutes); a run-time parameter of every node that takes objects.
MAX_MESH_TRIANGLES_PARAM = Param("max_mesh_triangles", MAX_MESH_TRIANGLES,
                                 "largest /grasp/object mesh accepted, triangles", low=4, high=1_000_000)
OBJECT_REVISION = Param("object_revision", 0, "the owner's count of object changes this object is "
                        "(-1: a follower's start-up values, not yet confirmed by the owner)", low=-1,
                        high=2**62, read_only=_SET_BY_NODE)
OBJECT_ID = Param("object_id", "", "digest of the object (geometry, mass, centre of mass, pose; empty: none)",
                  read_only=_SET_BY_NODE)
OBJECT_MESH = Param("object_mesh", "", "hash of the /grasp/object mesh the object is made of (republished "
                    "latched on <owner>/object_mesh); empty: the object is the object parameters'",
                    read_only=_SET_BY_NODE)
IDENTITY_PARAMS = (OBJECT_REVISION, OBJECT_ID, OBJECT_MESH)
IDENTITY = tuple(p.name for p in IDENTITY_PARAMS)


@dataclasses.dataclass(frozen=True)
class ObjectState:
    """What a node knows of the object, replaced as a whole (read from any thread).

    ``obj``: the object (None: no object). ``revision``, ``object_id``, ``mesh``: the owner's
    identity of it (:data:`IDENTITY`). ``ok`` False: this node cannot get the owner's current
    object and ``reason`` says why (``obj`` is then the last one it had: do not analyse it).
    """

    obj: GraspObject | None
    revision: int
    object_id: str
    mesh: str = ""
    ok: bool = True
    reason: str = ""

    def key_values(self) -> list[tuple[str, Any]]:
        """The object's identity as verdict / plan key-values."""
        return [("object_revision", int(self.revision)), ("object_id", self.object_id)]


def _mesh_object(vertices: np.ndarray, triangles: np.ndarray, values: dict[str, Any]) -> GraspObject:
    """The object of a received mesh with the mass, density and pose of the parameter values."""
    return from_arrays(vertices, triangles, mass=float(values["mass"]) or None, density=float(values["density"]),
                       pose=pose_from_position_rpy(values["position"], values["orientation_rpy"]),
                       name=MESH_OBJECT_NAME)


_POSE_KEYS = ("position", "orientation_rpy")


def _spec_object(values: dict[str, Any], previous: tuple[dict[str, Any], GraspObject | None] | None = None,
                 fast: bool = True) -> GraspObject | None:
    """The object of the parameter values. When only the pose differs from ``previous`` (values,
    object), the previous object moved (a stream of poses does not reload a mesh file each time);
    ``fast=False`` always loads (a follower's check when the moved object's digest is not the
    owner's, e.g. a -0.0 the loader would have made 0.0)."""
    if fast and previous is not None and previous[1] is not None and all(
            _plain(values[k]) == _plain(previous[0][k]) for k in OBJECT_PARAMETERS if k not in _POSE_KEYS):
        return previous[1].with_pose(pose_from_position_rpy(values["position"], values["orientation_rpy"]))
    spec = spec_from_values(values)
    return load_object(spec) if spec is not None else None


def _plain(v: Any) -> Any:
    return [float(x) for x in v] if isinstance(v, (list, tuple)) or type(v).__name__ == "array" else v


class ObjectInput:
    """The current object of a node (:meth:`state`) and a version number that changes with it.

    Declares the shared object parameters, ``max_mesh_triangles`` and the identity
    (:data:`IDENTITY`) in ``params``. ``owner``: this node owns the object (module doc); else it
    declares ``object_source`` and follows that node (``object_source:=''``: it owns its own).
    ``on_change(obj)`` is called on the executor thread whenever the object changes.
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
        for p in IDENTITY_PARAMS:
            params.add(p)
        self.version = 0
        self._cond = threading.Condition()
        obj = _spec_object(params.values())
        self._state = ObjectState(obj, -1 if self.source else 0, obj.digest() if obj is not None else "")
        self._mesh: tuple[str, np.ndarray, np.ndarray] | None = None  # owner: the received mesh in use
        if self.source:
            self._follow()
        else:
            self._identity_due = False
            self._keep_mesh = False
            params.on_change(OBJECT_PARAMETERS, self._prepare)
            node.add_post_set_parameters_callback(self._after_set)
            self._publish_identity()

    # ------------------------------------------------------------------ reading it
    def state(self, wait_s: float = 0.0) -> ObjectState:
        """The current state; a follower that has been told of a change it has not yet read from
        the owner waits up to ``wait_s`` for the answer, and past that the state says so."""
        with self._cond:
            if self.source and self._hints > self._answered:
                self._cond.wait_for(lambda: self._hints <= self._answered, timeout=wait_s)
                if self._hints > self._answered:
                    asked = time.monotonic() - self._hint_time
                    return dataclasses.replace(self._state, ok=False, reason=(
                        f"{self.source} announced an object change {asked:.2f} s ago and has not answered "
                        f"this node's request for it yet"))
            return self._state

    def state_reaching(self, wire: int, wait_s: float) -> ObjectState:
        """The state once it has the owner's revision ``wire`` (the 32 bits a contact cloud names,
        :func:`~handgrasp_ros.point_cloud.revisions_ahead`): a follower behind it asks the owner
        and waits up to ``wait_s``; past that the state says so (``ok`` False)."""
        with self._cond:
            if not self.source or revisions_ahead(wire, self._state.revision) <= 0:
                return self._state
            self._count_hint()  # asked by the next tick of the executor's timer (_tick)
            self._cond.wait_for(lambda: revisions_ahead(wire, self._state.revision) <= 0, timeout=wait_s)
            s = self._state
        if revisions_ahead(wire, s.revision) <= 0:
            return s
        return dataclasses.replace(s, ok=False, reason=(
            f"the contacts were computed for {self.source}'s object revision {wire}, which this node has "
            f"not read from it yet (it has revision {s.revision})"))

    @property
    def obj(self) -> GraspObject | None:
        return self._state.obj

    def _install(self, state: ObjectState) -> None:
        changed = state.obj is not self._state.obj
        with self._cond:
            self._state = state
            if changed:
                self.version += 1
            self._cond.notify_all()
        if changed and self._on_change is not None:
            self._on_change(state.obj)

    def _set_identity_params(self, s: ObjectState) -> None:
        self._params.set_internal({"object_revision": int(s.revision), "object_id": s.object_id,
                                   "object_mesh": s.mesh})

    # ------------------------------------------------------------------ owner
    def _publish_identity(self) -> None:
        self._identity_due = False
        self._set_identity_params(self._state)

    def _after_set(self, parameters) -> None:
        """After the parameters of a change are stored: the identity follows in a second set, so a
        follower that reads the identity reads the parameters of the same object."""
        if self._identity_due:
            self._publish_identity()

    def _owner_change(self, obj: GraspObject | None, mesh) -> None:
        self._mesh = mesh
        self._install(ObjectState(obj, self._state.revision + 1, obj.digest() if obj is not None else "",
                                  mesh[0] if mesh else ""))

    def _prepare(self, values: dict[str, Any], changed: set[str]):
        """Load the object of the new values (raises ObjectError to refuse them). A pose written
        by :meth:`on_pose` keeps a received mesh; any other change of the object parameters makes
        the object the parameters' again."""
        mesh = self._mesh if self._keep_mesh else None
        if mesh is not None:
            obj = _mesh_object(mesh[1], mesh[2], values)
        else:
            obj = _spec_object(values, (self._params.values(), None if self._mesh else self._state.obj))

        def commit() -> None:
            self._owner_change(obj, mesh)
            self._identity_due = True

        return commit

    def on_mesh(self, msg: Mesh) -> GraspObject:
        """``/grasp/object`` (owner): the object becomes this mesh, with the parameters' mass and pose."""
        v, t = mesh_arrays(msg, int(self._params["max_mesh_triangles"]))
        obj = _mesh_object(v, t, self._params.values())
        self._mesh_pub.publish(msg)  # before the identity names it: a follower asks once it is named
        self._owner_change(obj, (mesh_digest(v, t), v, t))
        self._publish_identity()
        return obj

    def on_pose(self, msg: PoseStamped) -> GraspObject:
        """``/grasp/object_pose`` (owner): written into ``position`` / ``orientation_rpy``."""
        T = object_pose_from_msg(msg)
        if self._state.obj is None:
            raise ObjectError("an object pose arrived before any object")
        self._keep_mesh = True
        try:
            result = self._params.set_internal({"position": [float(x) for x in T[:3, 3]],
                                                "orientation_rpy": [float(a) for a in rpy_from_matrix(T[:3, :3])]})
        finally:
            self._keep_mesh = False
        if not result.successful:
            raise ObjectError(f"object pose refused: {result.reason}")
        return self._state.obj

    # ------------------------------------------------------------------ follower
    def _follow(self) -> None:
        node = self._node
        self._hints = 0  # announcements of a change (events, meshes); _answered: of those, read back
        self._answered = 0
        self._hint_time = 0.0
        self._in_flight: tuple[float, int] | None = None  # (sent at, hints when sent)
        self._last_answer = float("-inf")
        self._meshes: OrderedDict[str, tuple[np.ndarray, np.ndarray]] = OrderedDict()
        self.refused_events = 0
        node.create_subscription(ParameterEvent, "/parameter_events", self._on_parameter_event,
                                 qos_profile_parameter_events)
        node.create_subscription(Mesh, f"{self.source}/object_mesh", self._on_owner_mesh, LATCHED)
        self._client = node.create_client(GetParameters, f"{self.source}/get_parameters")
        self._timer = node.create_timer(0.1, self._tick)
        self._set_identity_params(self._state)

    def _count_hint(self) -> None:
        """One more announced change to read from the owner (called with ``_cond`` held)."""
        if self._hints == self._answered:
            self._hint_time = time.monotonic()
        self._hints += 1

    def _hint(self) -> None:
        with self._cond:
            self._count_hint()
        self._tick()

    def _on_parameter_event(self, msg: ParameterEvent) -> None:
        """An event naming the owner: only a reason to ask the owner (the values in it are not used)."""
        if msg.node != self.source:
            return
        names = {p.name for p in list(msg.new_parameters) + list(msg.changed_parameters)}
        if names & (set(OBJECT_PARAMETERS) | set(IDENTITY)):
            self._hint()

    def _on_owner_mesh(self, msg: Mesh) -> None:
        try:
            v, t = mesh_arrays(msg, int(self._params["max_mesh_triangles"]))
        except ObjectError as e:
            self._node.get_logger().warning(f"mesh on {self.source}/object_mesh refused: {e}")
            return
        self._meshes[mesh_digest(v, t)] = (v, t)
        while len(self._meshes) > MESH_CACHE:
            self._meshes.popitem(last=False)
        if self._state.mesh or not self._state.ok:
            self._hint()

    def _tick(self) -> None:
        now = time.monotonic()
        if self._in_flight is not None and now - self._in_flight[0] < SYNC_RESEND_S:
            return
        with self._cond:
            owed = self._hints > self._answered
        if not owed and now - self._last_answer < POLL_S:
            return
        if not self._client.service_is_ready():
            return
        names = list(OBJECT_PARAMETERS) + list(IDENTITY)
        sent = (now, self._hints)
        self._in_flight = sent
        future = self._client.call_async(GetParameters.Request(names=names))
        future.add_done_callback(lambda fut: self._on_answer(fut, names, sent))

    def _on_answer(self, fut, names: list[str], sent: tuple[float, int]) -> None:
        if self._in_flight == sent:
            self._in_flight = None
        response = fut.result()
        if response is None:
            return
        self._last_answer = time.monotonic()
        try:
            state = self._read_owner(dict(zip(names, response.values)))
        finally:
            with self._cond:
                self._answered = max(self._answered, sent[1])
                self._cond.notify_all()
        if state is not None:
            self._install(state)

    def _read_owner(self, answer: dict[str, Any]) -> ObjectState | None:
        """The state of the owner's answer (None: unchanged)."""
        missing = [n for n in IDENTITY if answer[n].type == ParameterType.PARAMETER_NOT_SET]
        current = self._state
        if missing:
            return self._refuse(current, f"{self.source} has no {missing[0]} parameter: it does not own an object")
        values = {n: _plain(parameter_value_to_python(answer[n])) for n in answer}
        revision, object_id, mesh = int(values["object_revision"]), str(values["object_id"]), str(values["object_mesh"])
        if current.ok and (revision, object_id, mesh) == (current.revision, current.object_id, current.mesh):
            return None
        what = f"{self.source}'s object (revision {revision}, id {object_id or 'none'})"
        if object_id == current.object_id and mesh == current.mesh:
            obj = current.obj  # the same object under a new revision (e.g. the owner's start-up one)
        else:
            try:
                if mesh:
                    if mesh not in self._meshes:
                        return self._refuse(current, f"{what} is the mesh {mesh}, not received here yet on "
                                                     f"{self.source}/object_mesh")
                    obj = _mesh_object(*self._meshes[mesh], values)
                else:
                    previous = (self._params.values(), None if current.mesh else current.obj)
                    obj = _spec_object(values, previous)
                    if obj is not None and obj.digest() != object_id:
                        obj = _spec_object(values, previous, fast=False)
            except HandgraspError as e:
                return self._refuse(current, f"{what} cannot be built here: {e}")
            got = obj.digest() if obj is not None else ""
            if got != object_id:
                return self._refuse(current, f"{what} is not the one built here from its parameters (id {got}): "
                                             f"e.g. a mesh file that differs between the two")
        mirrored = self._params.set_internal({n: values[n] for n in OBJECT_PARAMETERS})
        if not mirrored.successful:
            return self._refuse(current, f"{what}: its parameters are refused here: {mirrored.reason}")
        state = ObjectState(obj, revision, object_id, mesh)
        self._set_identity_params(state)
        self._node.get_logger().info(f"object from {self.source}: revision {revision}, id {object_id}: {obj!r}")
        return state

    def _refuse(self, current: ObjectState, reason: str) -> ObjectState:
        if current.reason != reason:
            self._node.get_logger().warning(f"object: {reason}")
        return dataclasses.replace(current, ok=False, reason=reason)

    # ------------------------------------------------------------------ inputs
    def subscribe(self, bad) -> None:
        """The owner's ``/grasp/object`` and ``/grasp/object_pose`` (a follower takes the object from
        its owner only); a bad message is dropped via ``bad`` (a
        :class:`~handgrasp_ros.nodes.bad_input.BadInputLog`) with its reason."""
        if self.source:
            return

        def guarded(kind: str, handler):
            def callback(msg) -> None:
                try:
                    handler(msg)
                except HandgraspError as e:
                    bad.drop(kind, str(e))

            return callback

        name = self._node.get_name()
        self._mesh_pub = self._node.create_publisher(Mesh, "~/object_mesh", LATCHED)
        self._node.create_subscription(Mesh, topics.OBJECT_MESH, guarded("object mesh", self.on_mesh),
                                       input_qos(name, topics.OBJECT_MESH))
        self._node.create_subscription(PoseStamped, topics.OBJECT_POSE, guarded("object pose", self.on_pose),
                                       input_qos(name, topics.OBJECT_POSE))
