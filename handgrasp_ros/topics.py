"""The suite's ROS API as data: topic names and message types (see DESIGN.md).

Pure data (no rclpy), so the core, the nodes, the bag tools and the tests all
read the same contract.
"""

from __future__ import annotations

FINGERS = ("thumb", "index", "middle", "ring", "pinky")

WRIST_ANGLE = "/hand/wrist_angle"
CABLE_EXCURSION = "/hand/cable_excursion"
FOLD = "/hand/fold"
JOINT_STATES = "/hand/joint_states"
ROBOT_DESCRIPTION = "/robot_description"
FINGERTIPS = "/hand/fingertips"  # the free hand (from JOINT_STATES)
GRASP_FINGERTIPS = "/grasp/fingertips"  # the hand stopped at the object (from GRASP_JOINT_STATES)
IK_JOINT_STATES = "/hand/ik/joint_states"
GRASP_JOINT_STATES = "/grasp/joint_states"
CONTACTS = "/grasp/contacts"
WRENCH_NET = "/grasp/wrench/net"
CABLE_TENSION = "/grasp/cable_tension"
FORCE_CLOSURE = "/grasp/force_closure"
VERDICT = "/grasp/verdict"
MARKERS = "/grasp/markers"
OBJECT_MESH = "/grasp/object"
OBJECT_POSE = "/grasp/object_pose"
#: The /grasp/object mesh the object's owner uses, republished by it (latched) for the nodes
#: that follow it: ``<owner>/object_mesh``, here for the default owner (``object_source``).
OWNER_OBJECT_MESH = "/contact_node/object_mesh"
PLAN_POSES = "/grasp/plan/poses"
PLAN_SCORES = "/grasp/plan/scores"
PLAN_VERDICTS = "/grasp/plan/verdicts"
PLAN_JOINT_STATES = "/grasp/plan/joint_states"


def ik_target(finger: str) -> str:
    return f"/hand/ik/{finger}/target"


def finger_wrench(finger: str) -> str:
    return f"/grasp/wrench/{finger}"


#: Every topic of the suite -> its ROS type name (as rosbags and rclpy spell it).
TOPIC_TYPES: dict[str, str] = {
    WRIST_ANGLE: "std_msgs/msg/Float64",
    CABLE_EXCURSION: "std_msgs/msg/Float64",
    FOLD: "std_msgs/msg/Float64",
    JOINT_STATES: "sensor_msgs/msg/JointState",
    ROBOT_DESCRIPTION: "std_msgs/msg/String",
    FINGERTIPS: "geometry_msgs/msg/PoseArray",
    GRASP_FINGERTIPS: "geometry_msgs/msg/PoseArray",
    IK_JOINT_STATES: "sensor_msgs/msg/JointState",
    GRASP_JOINT_STATES: "sensor_msgs/msg/JointState",
    CONTACTS: "sensor_msgs/msg/PointCloud2",
    WRENCH_NET: "geometry_msgs/msg/WrenchStamped",
    CABLE_TENSION: "std_msgs/msg/Float64",
    FORCE_CLOSURE: "std_msgs/msg/Bool",
    VERDICT: "diagnostic_msgs/msg/DiagnosticArray",
    MARKERS: "visualization_msgs/msg/MarkerArray",
    OBJECT_MESH: "shape_msgs/msg/Mesh",
    OBJECT_POSE: "geometry_msgs/msg/PoseStamped",
    OWNER_OBJECT_MESH: "shape_msgs/msg/Mesh",
    PLAN_POSES: "geometry_msgs/msg/PoseArray",
    PLAN_SCORES: "std_msgs/msg/Float64MultiArray",
    PLAN_VERDICTS: "diagnostic_msgs/msg/DiagnosticArray",
    PLAN_JOINT_STATES: "sensor_msgs/msg/JointState",
    **{ik_target(f): "geometry_msgs/msg/PointStamped" for f in FINGERS},
    **{finger_wrench(f): "geometry_msgs/msg/WrenchStamped" for f in FINGERS + ("palm",)},  # palm: when it touches
}

#: Topics published with transient-local durability (late subscribers get the last one).
LATCHED = frozenset({ROBOT_DESCRIPTION, FORCE_CLOSURE, OWNER_OBJECT_MESH, PLAN_POSES, PLAN_SCORES, PLAN_VERDICTS, PLAN_JOINT_STATES})

#: The frame of every geometric quantity the suite publishes.
PALM_FRAME = "palm"
