"""contact_node: stop each finger where it first touches the object; publish the contacts.

Subscribes ``/hand/joint_states`` (free-space joint angles), ``/grasp/object``
(shape_msgs/Mesh, object frame, m) and ``/grasp/object_pose`` (geometry_msgs/PoseStamped,
frame ``palm``). Publishes, for every accepted joint state (stamp copied):

* ``/grasp/joint_states``: each finger stopped at its first contact, ``s_i = min(s, s_contact_i)``
  where ``s`` is the finger's fold recovered from its incoming joint angles
  (:meth:`CableModel.fold_from_joint_angles`); a finger that has not reached its contact keeps
  its incoming angles;
* ``/grasp/contacts``: sensor_msgs/PointCloud2, one point per contact present at that fold
  (layout in :mod:`handgrasp_ros.ros.contact_cloud`), each naming the ``object_revision`` of the
  object it was computed for.

With the hand config's ``finger_model: tendon`` (the finger as printed) each finger wraps the
object instead of stopping whole: ``/grasp/joint_states`` carries the wrapped angles at the
incoming fold (the links beyond the first that touches keep curling,
:mod:`~handgrasp_ros.contacts.wrapping`; the closing is computed once per object, up to
``s_max``, and read at each joint state's fold) and ``/grasp/contacts`` the links that touch by
then (a finger that has touched nothing keeps its incoming angles; ``mode`` does not apply to a
finger that wraps). First contacts are recomputed only when the object or its pose changes. Parameters: the object
(:mod:`handgrasp_ros.nodes.object_params`), ``mode`` (any_link | tip_first), ``s_max``,
``hand_config``, ``max_mesh_triangles`` (a larger ``/grasp/object`` is refused with the reason
and the old object keeps serving: the first-contact search grows faster than linearly with the
triangles and runs on the worker thread, where joint states wait for it). Bad input (NaN joint states, angles outside the URDF joint limits, a JointState array of the
wrong length (:class:`~handgrasp_ros.ros.joint_state_msg.JointStateReader`), an empty or malformed mesh, an unknown
frame, a pose outside the workspace bound of :mod:`~handgrasp_ros.ros.input_limits`) is
logged once, counted and dropped. A finger that overlaps the object at the open hand sends its
overlapping contacts (depth > 0) in the cloud, so grasp_node can say so. Joint states are worked
off in order on a worker thread (``KEEP_LAST`` 100; inputs that waited longer than
``STAGE_MAX_AGE_S`` = 0.5 s are skipped and counted, :mod:`~handgrasp_ros.nodes.qos`).
Nothing non-finite is published (:mod:`~handgrasp_ros.ros.output_check`).
"""

from __future__ import annotations

import sys

from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2

from handgrasp_ros import topics
from handgrasp_ros.contacts import IN_COLLISION_AT_OPEN, FirstContactSolver, HandClosure
from handgrasp_ros.contacts.wrapping import wrap_hand, wrapped_hand
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.input_queue import InputQueue
from handgrasp_ros.nodes.node_main import drain_until_quiet, run_node
from handgrasp_ros.nodes.object_input import ObjectInput
from handgrasp_ros.nodes.parameters import HAND_CONFIG, MODE, Param, ParameterSet
from handgrasp_ros.nodes.qos import STAGE_MAX_AGE_S, STAGE_QUEUE_DEPTH, STREAM, input_qos
from handgrasp_ros.objects import GraspObject
from handgrasp_ros.ros.contact_cloud import contacts_to_cloud
from handgrasp_ros.ros.joint_state_msg import JointLimits, JointStateReader, JointStateRejected, make_joint_state
from handgrasp_ros.ros.output_check import refuse_reason

#: contact_node's parameters (code defaults = config/handgrasp.yaml); the object parameters
#: (:mod:`handgrasp_ros.nodes.object_params`) are added by :class:`ObjectInput`: contact_node owns them.
PARAMETERS = (
    HAND_CONFIG,
    MODE,
    Param("s_max", 1.0, "largest fold searched for a first contact", low=0.0, high=1.0, low_open=True),
)


class ContactNode(Node):
    def __init__(self) -> None:
        super().__init__("contact_node")
        self.params = ParameterSet(self, PARAMETERS)
        self.object_input = ObjectInput(self, self.params, owner=True, on_change=self._on_object)
        config = load_hand_config(self.params["hand_config"] or None)
        self.kin = HandKinematics(config)
        self.cable = self.kin.cable
        self.solver = FirstContactSolver(self.kin)
        self.mode = str(self.params["mode"])
        self.s_max = float(self.params["s_max"])
        self.params.on_change(("mode", "s_max"), self._prepare_search)
        self.bad = BadInputLog(self.get_logger())
        self.joint_states = JointStateReader(self.kin, JointLimits(config))
        self.queue = InputQueue("joint state", self._process_joint_state,
                                STAGE_QUEUE_DEPTH, self.bad, max_age_s=STAGE_MAX_AGE_S)
        self.closure: HandClosure | None = None
        self.wraps: dict | None = None  # tendon fingers: how each closes on the object (with closure)
        self.published = 0
        self._closure_obj: GraspObject | None = None
        self.pub_js = self.create_publisher(JointState, topics.GRASP_JOINT_STATES, STREAM)
        self.pub_contacts = self.create_publisher(PointCloud2, topics.CONTACTS, STREAM)
        self.create_subscription(JointState, topics.JOINT_STATES, self.on_joint_state,
                                 input_qos("contact_node", topics.JOINT_STATES))
        self.object_input.subscribe(self.bad)
        self.get_logger().info(
            f"contact_node: mode {self.mode}, object {self.obj!r}" if self.obj is not None
            else f"contact_node: mode {self.mode}, no object yet (waiting for {topics.OBJECT_MESH})"
        )

    def _prepare_search(self, values, changed):
        """mode / s_max at run time: the first contacts are searched again for the next joint state."""
        def commit() -> None:
            self.mode, self.s_max = str(values["mode"]), float(values["s_max"])
            self.closure = None

        return commit

    # ------------------------------------------------------------------ object input
    @property
    def obj(self) -> GraspObject | None:
        return self.object_input.obj

    def _on_object(self, obj: GraspObject | None) -> None:
        s = self.object_input.state()
        self.get_logger().info(f"object revision {s.revision}, id {s.object_id or 'none'}: {obj!r}")

    # ------------------------------------------------------------------ joint states
    def on_joint_state(self, msg: JointState) -> None:
        """Subscription callback: queue for the worker thread (newest kept, see InputQueue)."""
        self.queue.put(msg)

    def _process_joint_state(self, msg: JointState) -> None:
        try:
            angles = self.joint_states.angles(msg)
        except JointStateRejected as e:
            self.bad.drop(f"joint state ({e.kind})", str(e))
            return
        try:
            folds = {f.name: self.cable.fold_from_joint_angles(f.name, angles[self.cable.finger_slice(f.name)])[0]
                     for f in self.kin.config.fingers}
        except HandgraspError as e:
            self.bad.drop("joint state", str(e))
            return
        state = self.object_input.state()  # the object and its revision, read together
        obj = state.obj
        if obj is None:
            return
        # One local reference: a run-time mode / s_max change (executor thread) resets self.closure.
        closure = self.closure
        if closure is None or self._closure_obj is not obj:
            mode, s_max = self.mode, self.s_max  # one value of each for both searches
            try:
                closure = self.solver.close_hand(obj, s_max, mode)
                self.wraps = (wrap_hand(self.kin, obj, fold=s_max, closure=closure)
                              if self.kin.config.finger_model == "tendon" else None)
            except HandgraspError as e:
                self.closure = None
                self.bad.drop("object", str(e))
                return
            self.closure, self._closure_obj = closure, obj
            for r in closure.results.values():
                if r.status == IN_COLLISION_AT_OPEN:
                    self.bad.warn_once(f"{r.finger} in collision", r.message)
        # s_i = min(s, s_contact_i) (HandClosure.folds); a finger short of its contact keeps its
        # incoming angles, a stopped one takes the cam's angles at its stop.
        stopped = angles.copy()
        wraps = self.wraps
        if wraps is None:
            for f, s_i in closure.folds(folds).items():
                if s_i < folds[f]:
                    stopped[self.cable.finger_slice(f)] = self.cable.finger_joint_angles(f, s_i)
            contacts = list(closure.contacts_at(folds))
        else:  # tendon fingers: the wrapped angles and the links touching by this fold
            wrapped, contacts = wrapped_hand(self.kin, closure, wraps, folds)
            for f, q in wrapped.items():
                stopped[self.cable.finger_slice(f)] = q
        stamp = msg.header.stamp
        # A finger overlapping the object at the open hand has no accepted contact; its
        # overlapping contacts (depth > 0) go out so that grasp_node can say so.
        contacts += [c for r in closure.results.values() if r.status == IN_COLLISION_AT_OPEN for c in r.contacts]
        out = [(topics.GRASP_JOINT_STATES, self.pub_js,
                make_joint_state(self.kin.joint_names, stopped, stamp, frame_id=msg.header.frame_id)),
               (topics.CONTACTS, self.pub_contacts,
                contacts_to_cloud(contacts, self.kin.link_names, stamp, topics.PALM_FRAME, state.revision))]
        for topic, _, m in out:
            reason = refuse_reason(topic, m)
            if reason is not None:
                self.bad.drop("non-finite output", f"not published: {reason}")
                return
        for _, pub, m in out:
            pub.publish(m)
        self.published += 1

    def drain(self, executor) -> None:
        """At a stop: the joint states still queued are taken (:func:`drain_until_quiet`)."""
        drain_until_quiet(executor, lambda: self.queue.received)

    def finish(self) -> None:
        """Summary at exit: every joint state received is processed (published, dropped with a
        reason, or no object yet) or skipped as stale."""
        self.queue.close()
        self.get_logger().info(f"processed {self.queue.processed} joint states; dropped {dict(self.bad.counts)}; "
                               f"skipped stale joint states {self.queue.skipped}; received {self.queue.received}; "
                               f"published {self.published} contact sets")


def main(args: list[str] | None = None) -> int:
    return run_node("contact_node", ContactNode, args)


if __name__ == "__main__":
    sys.exit(main())
