"""kinematics_node: joint states -> fingertip poses; IK targets -> joint states.

Subscribes
  ``/hand/joint_states`` (the free hand) and ``/grasp/joint_states`` (the hand stopped at the
  object), sensor_msgs/JointState. One topic, one meaning: every accepted message on
  ``/hand/joint_states`` gives one ``/hand/fingertips``, every accepted message on
  ``/grasp/joint_states`` one ``/grasp/fingertips`` (geometry_msgs/PoseArray, frame ``palm``,
  stamp copied from the joint state, order thumb, index, middle, ring, pinky). The two are
  kept as two separate configurations, and each output topic follows its own input in order,
  so its stamps go forwards whenever its joint states' do (cable_node's and contact_node's do).
  Partial joint states (a subset of the 14 names, any order) are accepted: the named
  joints are updated, the others keep their last values (0 rad = open hand before the first
  message).
  ``/hand/ik/<finger>/target`` (geometry_msgs/PointStamped, m, frame ``palm`` or empty):
  solved with constrained FABRIK; publishes ``/hand/ik/joint_states`` (sensor_msgs/JointState
  with that finger's joint names, rad; stamp copied from the target, or now when it is 0) and
  logs the residual and whether the target is reachable.

Bad input — non-finite values, angles outside the URDF joint limits (beyond
:data:`~handgrasp_ros.ros.joint_state_msg.LIMIT_TOLERANCE_RAD`), unknown or repeated joint
names, a position, velocity or effort array of the wrong length (:class:`~handgrasp_ros.ros.joint_state_msg.JointStateReader`), an IK target in another frame — is dropped with a reason through
:class:`BadInputLog` (logged once per kind, counted); the node keeps its last good state.

Parameters: ``hand_config`` (path, "" = the package's), ``fabrik_tolerance`` (m),
``fabrik_max_iterations``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from geometry_msgs.msg import PointStamped, PoseArray
from rclpy.node import Node
from sensor_msgs.msg import JointState

from handgrasp_ros import topics
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.kinematics.fabrik import FabrikSolver
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.node_main import run_node
from handgrasp_ros.nodes.parameters import HAND_CONFIG, Param, ParameterSet
from handgrasp_ros.nodes.qos import STREAM, input_qos
from handgrasp_ros.ros.joint_state_msg import JointLimits, JointStateReader, JointStateRejected, make_joint_state
from handgrasp_ros.ros.pose_msg import pose_msg


class JointStateMerger:
    """The last configuration of one joint-state source, updated from (possibly partial) messages.

    Angles in rad, suite joint order. A message is read by the one
    :class:`~handgrasp_ros.ros.joint_state_msg.JointStateReader` (partial updates allowed);
    :meth:`update` raises its :class:`JointStateRejected` with the reason and leaves the state
    untouched when the message is bad.
    """

    def __init__(self, kin: HandKinematics, limits: JointLimits) -> None:
        self.reader = JointStateReader(kin, limits, partial=True)
        self._index = {n: i for i, n in enumerate(kin.joint_names)}
        self.angles = np.zeros(len(kin.joint_names))

    def update(self, msg: JointState) -> np.ndarray:
        given = self.reader.angles(msg)
        for n in msg.name:
            i = self._index[n]
            self.angles[i] = given[i]
        return self.angles


#: kinematics_node's parameters (code defaults = config/handgrasp.yaml).
PARAMETERS = (
    HAND_CONFIG,
    Param("fabrik_tolerance", 1e-4, "tip distance that counts as reached, m", low=0.0, high=0.1, low_open=True),
    Param("fabrik_max_iterations", 30, "FABRIK iterations (forward + backward reach) per IK target", low=1, high=10000),
)


class KinematicsNode(Node):
    def __init__(self) -> None:
        super().__init__("kinematics_node")
        self.params = ParameterSet(self, PARAMETERS)
        config = load_hand_config(self.params["hand_config"] or None)
        self.kin = HandKinematics(config)
        _ = self.kin.model  # load Pinocchio now (HandKinematics defers it), not in the first callback
        self.ik = FabrikSolver(
            config,
            tolerance=float(self.params["fabrik_tolerance"]),
            max_iterations=int(self.params["fabrik_max_iterations"]),
            chains={**self.kin.planar_chains, **self.kin.not_planar},  # the URDF parsed once
        )
        self.params.on_change(("fabrik_tolerance", "fabrik_max_iterations"), self._prepare_ik)
        self.bad = BadInputLog(self.get_logger())
        limits = JointLimits(config)
        self.states = {t: JointStateMerger(self.kin, limits)
                       for t in (topics.JOINT_STATES, topics.GRASP_JOINT_STATES)}
        #: joint-state topic -> its fingertips topic (free hand, stopped hand)
        self.pub_tips = {topics.JOINT_STATES: self.create_publisher(PoseArray, topics.FINGERTIPS, STREAM),
                         topics.GRASP_JOINT_STATES: self.create_publisher(PoseArray, topics.GRASP_FINGERTIPS, STREAM)}
        self.pub_ik = self.create_publisher(JointState, topics.IK_JOINT_STATES, STREAM)
        for t in self.states:
            self.create_subscription(JointState, t, lambda m, t=t: self.on_joint_state(t, m), input_qos("kinematics_node", t))
        for f in config.finger_names:
            self.create_subscription(PointStamped, topics.ik_target(f), lambda m, f=f: self.on_target(f, m), STREAM)
        self.get_logger().info(
            f"kinematics_node: {len(self.kin.joint_names)} joints, fingers {', '.join(config.finger_names)}; "
            f"FABRIK tolerance {self.ik.tolerance:g} m, max {self.ik.max_iterations} iterations"
        )

    def _prepare_ik(self, values, changed):
        """FABRIK tolerance and iteration cap at run time (the next IK target uses them)."""
        def commit() -> None:
            self.ik.tolerance = float(values["fabrik_tolerance"])
            self.ik.max_iterations = int(values["fabrik_max_iterations"])

        return commit

    def on_joint_state(self, topic: str, msg: JointState) -> None:
        try:
            angles = self.states[topic].update(msg)
        except JointStateRejected as e:
            self.bad.drop(f"joint state on {topic} ({e.kind})", str(e))
            return
        out = PoseArray()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = topics.PALM_FRAME
        out.poses = [pose_msg(T) for T in self.kin.fingertip_poses(angles)]
        self.pub_tips[topic].publish(out)

    def on_target(self, finger: str, msg: PointStamped) -> None:
        frame = msg.header.frame_id
        if frame not in ("", topics.PALM_FRAME):
            self.bad.drop(f"{finger} IK target (frame)",
                          f"frame '{frame}' is not '{topics.PALM_FRAME}' (no tf here: send targets in the palm frame)")
            return
        p = (msg.point.x, msg.point.y, msg.point.z)
        if not all(math.isfinite(v) for v in p):
            self.bad.drop(f"{finger} IK target (non-finite)", f"target {list(p)} is not finite")
            return
        try:
            r = self.ik.solve(finger, p)
        except HandgraspError as e:
            self.bad.drop(f"{finger} IK target", str(e))
            return
        stamp = msg.header.stamp if (msg.header.stamp.sec or msg.header.stamp.nanosec) else self.get_clock().now().to_msg()
        self.pub_ik.publish(make_joint_state(self.ik.config.finger(finger).joint_names, np.asarray(r.angles), stamp))
        self.get_logger().info(
            f"IK {finger}: target {[round(v, 6) for v in p]} m -> angles {[round(a, 6) for a in r.angles]} rad, "
            f"residual {r.residual:.3g} m, {'reachable' if r.reachable else 'UNREACHABLE (nearest configuration)'}"
            + (f", projected onto the finger plane ({r.off_plane_distance:.3g} m off)" if r.projected else "")
            + f", {r.iterations} iterations"
        )


def main(args: list[str] | None = None) -> int:
    return run_node("kinematics_node", KinematicsNode, args)


if __name__ == "__main__":
    sys.exit(main())
