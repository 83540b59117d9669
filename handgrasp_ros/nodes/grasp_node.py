"""grasp_node: contacts -> forces that hold the object, cable tension, force closure, verdict.

Subscribes ``/grasp/contacts`` (PointCloud2, see :mod:`~handgrasp_ros.ros.contact_cloud`) and
``/grasp/joint_states`` (the stopped hand, for the cable statics); the object is contact_node's
(``object_source``, confirmed with it: :mod:`~handgrasp_ros.nodes.object_input`), and every
verdict names it (``object_revision``, ``object_id``). While the owner's current object cannot
be had here the verdict says so (ERROR, ``reason_code`` ``object_not_synchronised``) and
nothing is analysed. Each cloud names the object revision its contacts were computed for: a
cloud of an earlier revision (in flight when the object changed) is dropped and counted
("contacts of an earlier object"), never analysed with the new object; one of a revision this
node has not read yet waits for it (up to ``OBJECT_CHANGE_WAIT_S``, then the verdict says so).
For every contact cloud it publishes, with the cloud's stamp:
``/grasp/wrench/<finger>`` (and ``/grasp/wrench/palm`` when the palm touches) and
``/grasp/wrench/net`` (WrenchStamped, palm frame, about the object centroid; min-norm forces),
``/grasp/cable_tension`` (Float64, N: least total tension; NaN when the object cannot be held),
``/grasp/force_closure`` (Bool, transient local), ``/grasp/verdict`` (DiagnosticArray) and
``/grasp/markers`` (MarkerArray). An unchanged contact set (same cloud bytes, same joint
state of the touching fingers, same object) is not analysed again: the last results are republished with the new stamp.

Hostile input (issue 18): a cloud outside the bounds of :mod:`~handgrasp_ros.ros.contact_cloud`
(more than 64 points, unknown datatypes, finger / link / depth out of range) is refused with the
reason. A cloud with a contact deeper than
:data:`~handgrasp_ros.grasp.verdict.OVERLAP_DEPTH_M` (the touching tolerance, 1e-5 m) means the
object overlaps the open hand (contact_node sends the overlapping links' contacts): the verdict
says so (ERROR, ``reason_code`` ``object_overlaps_hand``; the planner's rule for an inadmissible
presentation), ``/grasp/cable_tension`` is NaN (cannot hold),
``/grasp/force_closure`` false, and no wrench is published. No output holds a non-finite number
except where :mod:`~handgrasp_ros.ros.output_check` documents it; an output message that would
is not published (counted, the reason logged once); the verdict and the other outputs still are. Clouds are analysed in order on a worker thread (``KEEP_LAST`` 100; clouds that waited
longer than 0.5 s are skipped and counted, see :mod:`~handgrasp_ros.nodes.qos`).
"""

from __future__ import annotations

import sys
from collections import OrderedDict, deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Bool, Float64, Header
from visualization_msgs.msg import MarkerArray

from handgrasp_ros import topics
from handgrasp_ros.evaluation import analyse_contacts
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.grasp.finger_wrenches import result_wrenches
from handgrasp_ros.grasp.verdict import CANNOT_HOLD_N, overlap_reason, overlapping
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.input_queue import InputQueue
from handgrasp_ros.nodes.node_main import drain_until_quiet, run_node
from handgrasp_ros.nodes.object_input import OBJECT_CHANGE_WAIT_S, ObjectInput
from handgrasp_ros.nodes.parameters import (
    CONE,
    CONE_FACETS,
    CONTACT_MODEL,
    EPSILON,
    FATIGUE_FREE_FRACTION,
    GRAVITY_DIRECTION,
    HAND_CONFIG,
    MU,
    STABILITY,
    TRANSMISSION,
    WEARER_MAX_CABLE_FORCE,
    Param,
    ParameterSet,
)
from handgrasp_ros.nodes.qos import LATCHED, STAGE_MAX_AGE_S, STAGE_QUEUE_DEPTH, STREAM, input_qos
from handgrasp_ros.point_cloud import revisions_ahead
from handgrasp_ros.ros.contact_cloud import ContactCloud, read_contact_cloud
from handgrasp_ros.ros.grasp_msgs import (
    ResultOutputs,
    overlap_verdict_msg,
    result_outputs,
    unsynchronised_verdict_msg,
    verdict_msg,
    wrench_msg,
)
from handgrasp_ros.ros.joint_state_msg import JointLimits, JointStateReader, JointStateRejected
from handgrasp_ros.ros.markers import markers_msg
from handgrasp_ros.ros.output_check import refuse_reason
from handgrasp_ros.settings import GraspSettings, from_parameters

#: grasp_node's parameters (code defaults = config/handgrasp.yaml). All but hand_config are
#: applied at run time (the next contact cloud is analysed with them); the object parameters
#: follow ``object_source`` (:class:`ObjectInput`).
PARAMETERS = (
    HAND_CONFIG,
    MU,
    CONTACT_MODEL,
    CONE_FACETS,
    CONE,
    GRAVITY_DIRECTION,
    EPSILON,
    WEARER_MAX_CABLE_FORCE,
    FATIGUE_FREE_FRACTION,
    STABILITY,
    TRANSMISSION,
    Param("marker_force_scale", 0.01, "m of arrow per N in /grasp/markers", low=0.0, high=1.0, low_open=True),
)
SETTINGS_PARAMETERS = tuple(p.name for p in PARAMETERS if not p.read_only)


def settings_from_values(values) -> GraspSettings:
    """The analysis settings of grasp_node's (already validated) parameter values."""
    return from_parameters(values)


#: Joint states kept to pair a contact cloud with the joint state of the same stamp.
JOINT_STATE_HISTORY = 200


class GraspNode(Node):
    def __init__(self) -> None:
        super().__init__("grasp_node")
        self.params = ParameterSet(self, PARAMETERS)
        self.object_input = ObjectInput(self, self.params, owner=False)
        self.kin = HandKinematics(load_hand_config(self.params["hand_config"] or None))
        self.settings = settings_from_values(self.params.values())
        self.force_scale = float(self.params["marker_force_scale"])
        self.settings_version = 0
        self.params.on_change(SETTINGS_PARAMETERS, self._prepare_settings)
        self.bad = BadInputLog(self.get_logger())
        self.joint_state_reader = JointStateReader(self.kin, JointLimits(self.kin.config))
        self.queue = InputQueue("contact cloud", lambda item: self._analyse(*item),
                                STAGE_QUEUE_DEPTH, self.bad, max_age_s=STAGE_MAX_AGE_S)
        self.joint_states: OrderedDict[tuple[int, int], np.ndarray] = OrderedDict()
        self.latest_angles: np.ndarray | None = None
        self.pending: deque[tuple[tuple[int, int], PointCloud2, ContactCloud]] = deque()
        self._last_key: tuple | None = None
        self._last_out: tuple | None = None
        self.analysed = 0
        self.unsynchronised = 0
        self.received = 0  # contact clouds taken; each is answered (a verdict), skipped or dropped
        self.answered = 0

        self.fingers = tuple(f.name for f in self.kin.config.fingers)
        self.pub_wrench = {f: self.create_publisher(WrenchStamped, topics.finger_wrench(f), STREAM)
                           for f in self.fingers + ("palm",)}
        self.pub_net = self.create_publisher(WrenchStamped, topics.WRENCH_NET, STREAM)
        self.pub_tension = self.create_publisher(Float64, topics.CABLE_TENSION, STREAM)
        self.pub_closure = self.create_publisher(Bool, topics.FORCE_CLOSURE, LATCHED)
        self.pub_verdict = self.create_publisher(DiagnosticArray, topics.VERDICT, STREAM)
        self.pub_markers = self.create_publisher(MarkerArray, topics.MARKERS, STREAM)
        self.create_subscription(JointState, topics.GRASP_JOINT_STATES, self.on_joint_state,
                                 input_qos("grasp_node", topics.GRASP_JOINT_STATES))
        self.create_subscription(PointCloud2, topics.CONTACTS, self.on_contacts, input_qos("grasp_node", topics.CONTACTS))
        self.object_input.subscribe(self.bad)
        obj = self.object_input.obj
        self.get_logger().info(f"grasp_node: {self.settings}, object {obj!r}")

    def _prepare_settings(self, values, changed):
        """Analysis parameters at run time: the next contact cloud is analysed with them."""
        settings = settings_from_values(values)

        def commit() -> None:
            self.settings = settings
            self.force_scale = float(values["marker_force_scale"])
            self.settings_version += 1

        return commit

    # ------------------------------------------------------------------ inputs
    def on_joint_state(self, msg: JointState) -> None:
        try:
            angles = self.joint_state_reader.angles(msg)
        except JointStateRejected as e:
            self.bad.drop(f"joint state ({e.kind})", str(e))
            return
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        self.latest_angles = angles
        self.joint_states[stamp] = angles
        while len(self.joint_states) > JOINT_STATE_HISTORY:
            self.joint_states.popitem(last=False)
        # Clouds that came before their joint state (or whose joint state was lost) go now, in order.
        while self.pending and self.pending[0][0] <= stamp:
            _, msg, cloud = self.pending.popleft()
            self.queue.put((msg, cloud))

    def on_contacts(self, msg: PointCloud2) -> None:
        self.received += 1
        if self.object_input.obj is None:
            self.bad.drop("contacts without object", "no object known yet (set the object parameters or publish /grasp/object)")
            return
        if msg.header.frame_id not in (topics.PALM_FRAME, ""):
            self.bad.drop("contacts frame", f"frame {msg.header.frame_id!r} is not {topics.PALM_FRAME!r}")
            return
        try:
            cloud = read_contact_cloud(msg, self.kin.link_names)
        except (HandgraspError, ValueError) as e:
            self.bad.drop("contacts cloud", f"malformed point cloud: {e}")
            return
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        touching = any(c.finger != "palm" for c in cloud.contacts)
        if (touching and stamp not in self.joint_states and self.count_publishers(topics.GRASP_JOINT_STATES) > 0
                and (self.latest_stamp is None or stamp > self.latest_stamp)):
            # contact_node publishes the stopped joint state and the cloud with the same stamp, but
            # they may be taken in either order: the cable statics need this cloud's joint state.
            self.pending.append((stamp, msg, cloud))
            while len(self.pending) > JOINT_STATE_HISTORY:
                _, m, c = self.pending.popleft()
                self.queue.put((m, c))
            return
        self.queue.put((msg, cloud))

    @property
    def latest_stamp(self) -> tuple[int, int] | None:
        return next(reversed(self.joint_states)) if self.joint_states else None

    def _analyse(self, msg: PointCloud2, cloud: ContactCloud) -> None:
        contacts = cloud.contacts
        # A change the owner announced is read back before the next cloud is analysed (a few ms).
        state = self.object_input.state(wait_s=OBJECT_CHANGE_WAIT_S)
        # the revision a cloud names is its owner's: compared only while this node follows one
        if cloud.object_revision is not None and state.ok and self.object_input.source:
            if revisions_ahead(cloud.object_revision, state.revision) > 0:
                # the owner has a newer object than this node has read: read it (up to the wait)
                state = self.object_input.state_reaching(cloud.object_revision, OBJECT_CHANGE_WAIT_S)
            if state.ok and revisions_ahead(cloud.object_revision, state.revision) < 0:
                # computed for an earlier object (in flight when it changed, or overtaken by a
                # second change during the wait): never analysed with this one
                self.bad.drop("contacts of an earlier object",
                              f"contact cloud computed for object revision {cloud.object_revision}, this "
                              f"node has revision {state.revision}")
                return
        if not state.ok:
            self._send(self._unsynchronised_messages(msg.header, state, len(contacts)), msg.header.stamp)
            return
        obj = state.obj
        if obj is None:
            self.bad.drop("contacts without object", "the object owner has no object")
            return
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        angles = self.joint_states.get(stamp, self.latest_angles)
        if angles is None:
            angles = self.kin.angles_from_folds(0.0)
        # Only the touching fingers' joints enter the analysis (their contact Jacobians).
        touching = sorted({c.finger for c in contacts if c.finger != "palm"})
        key = (bytes(msg.data), state.revision, state.object_id, self.settings_version,
               tuple(angles[self.kin.cable.finger_slice(f)].tobytes() for f in touching))
        if key == self._last_key and self._last_out is not None:
            self._send(self._last_out, msg.header.stamp)
            return
        deep = overlapping(contacts)
        if deep:
            out = self._overlap_messages(msg.header, deep, obj.name, obj.mass, state.key_values())
            self._last_key, self._last_out = key, out
            self._send(out, msg.header.stamp)
            return
        try:
            result = analyse_contacts(self.kin, obj, contacts, angles, self.settings)
        except HandgraspError as e:
            self.bad.drop("contacts analysis", str(e))
            return
        self.analysed += 1
        wrenches = result_wrenches(result, obj.centroid_palm)
        if any(c.finger == "palm" for c in result.contacts):
            wrenches.setdefault("palm", np.zeros(6))
        outputs = result_outputs(result, wrenches, self.fingers)
        out = self._messages(msg.header, result, outputs, obj.name, obj.mass, state.key_values())
        kept = []
        for pub, m in out:
            reason = refuse_reason(pub.topic_name, m)
            if reason is None:
                kept.append((pub, m))
            else:  # the one output check (ros/output_check.py): only the documented NaN tension passes
                self.bad.drop("non-finite output", f"not published: {reason}")
        out = kept
        self._last_key, self._last_out = key, out
        self._send(out, msg.header.stamp)

    # ------------------------------------------------------------------ outputs
    def _messages(self, cloud_header: Header, result, outputs: ResultOutputs, name: str, mass: float,
                  object_keys) -> list[tuple]:
        """(publisher, message) of every output of one analysis, built once.

        ``outputs`` (:func:`~handgrasp_ros.ros.grasp_msgs.result_outputs`) holds the one
        meaning of "cannot hold" on every topic. An unchanged contact set republishes these with
        the new stamp (:meth:`_send`): building the markers and the verdict again for every
        cloud cost ~3 ms of the ~3.5 ms per message.
        """
        header = Header(stamp=cloud_header.stamp, frame_id=topics.PALM_FRAME)
        out: list[tuple] = [(self.pub_wrench[f], wrench_msg(w, header)) for f, w in outputs.wrenches.items()]
        out.append((self.pub_net, wrench_msg(outputs.net, header)))
        out.append((self.pub_tension, Float64(data=outputs.tension_N)))
        out.append((self.pub_closure, Bool(data=bool(result.force_closure))))
        out.append((self.pub_verdict, verdict_msg(result, header, name, mass, result.timings_s.get("total", 0.0),
                                                  object_keys)))
        out.append((self.pub_markers, markers_msg(result.contacts, outputs.forces, self.settings.mu, header,
                                                  self.force_scale, cone_facets=self.settings.cone_facets)))
        return out

    def _overlap_messages(self, cloud_header: Header, deep: list, name: str, mass: float, object_keys) -> list[tuple]:
        """The outputs for an object that overlaps the hand: a verdict saying so, the
        documented "cannot hold" tension (NaN), no force closure, no wrench."""
        header = Header(stamp=cloud_header.stamp, frame_id=topics.PALM_FRAME)
        self.bad.warn_once("object overlaps the hand", overlap_reason(deep))
        return [(self.pub_tension, Float64(data=CANNOT_HOLD_N)),
                (self.pub_closure, Bool(data=False)),
                (self.pub_verdict, overlap_verdict_msg(header, deep, name, mass, object_keys))]

    def _unsynchronised_messages(self, cloud_header: Header, state, contacts: int) -> list[tuple]:
        """The outputs while this node cannot get the owner's object: a verdict saying why, the
        "cannot hold" tension (NaN), no force closure, no wrench; nothing is analysed."""
        header = Header(stamp=cloud_header.stamp, frame_id=topics.PALM_FRAME)
        self.unsynchronised += 1
        return [(self.pub_tension, Float64(data=float("nan"))),
                (self.pub_closure, Bool(data=False)),
                (self.pub_verdict, unsynchronised_verdict_msg(header, state.reason, contacts, state.key_values()))]

    def _send(self, out: list[tuple], stamp) -> None:
        """Publish the messages of :meth:`_messages` with every header stamped ``stamp``.

        The markers (volatile, for viewers only; ~100 points to convert per message) are
        skipped while nothing subscribes to them.
        """
        for pub, m in out:
            if isinstance(m, MarkerArray):
                if pub.get_subscription_count() == 0:
                    continue
                for marker in m.markers:
                    marker.header.stamp = stamp
            elif hasattr(m, "header"):
                m.header.stamp = stamp
            pub.publish(m)
        self.answered += 1

    def drain(self, executor) -> None:
        """At a stop: the contact clouds still queued are taken (:func:`drain_until_quiet`)."""
        drain_until_quiet(executor, lambda: self.received)

    def finish(self) -> None:
        """Summary at exit: every contact cloud received is answered with a verdict (analysed, an
        unchanged set republished, or object not synchronised), skipped as stale or dropped with a
        reason; clouds still waiting for their joint state are answered now."""
        while self.pending:
            _, msg, cloud = self.pending.popleft()
            self.queue.put((msg, cloud))
        self.queue.close()
        self.get_logger().info(f"analysed {self.analysed} contact sets; dropped {dict(self.bad.counts)}; "
                               f"skipped stale contact clouds {self.queue.skipped}; received {self.received} "
                               f"contact clouds; answered {self.answered} (object not synchronised "
                               f"{self.unsynchronised})")


def main(args: list[str] | None = None) -> int:
    return run_node("grasp_node", GraspNode, args)


if __name__ == "__main__":
    sys.exit(main())
