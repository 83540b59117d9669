grasp_cable_tension.yaml:
  topic: /grasp/cable_tension
  type: std_msgs/msg/Float64
grasp_contacts.yaml:
  topic: /grasp/contacts
  type: sensor_msgs/msg/PointCloud2
grasp_fingertips.yaml:
  topic: /grasp/fingertips
  type: geometry_msgs/msg/PoseArray
grasp_force_closure.yaml:
  topic: /grasp/force_closure
  type: std_msgs/msg/Bool
grasp_joint_states.yaml:
  topic: /grasp/joint_states
  type: sensor_msgs/msg/JointState
grasp_markers.yaml:
  topic: /grasp/markers
  type: visualization_msgs/msg/MarkerArray
grasp_object.yaml:
  topic: /grasp/object
  type: shape_msgs/msg/Mesh
grasp_object_pose.yaml:
  topic: /grasp/object_pose
  type: geometry_msgs/msg/PoseStamped
grasp_verdict.yaml:
  topic: /grasp/verdict
  type: diagnostic_msgs/msg/DiagnosticArray
grasp_wrench_index.yaml:
  topic: /grasp/wrench/index
  type: geometry_msgs/msg/WrenchStamped
grasp_wrench_middle.yaml:
  topic: /grasp/wrench/middle
  type: geometry_msgs/msg/WrenchStamped
grasp_wrench_net.yaml:
  topic: /grasp/wrench/net
  type: geometry_msgs/msg/WrenchStamped
grasp_wrench_pinky.yaml:
  topic: /grasp/wrench/pinky
  type: geometry_msgs/msg/WrenchStamped
grasp_wrench_ring.yaml:
  topic: /grasp/wrench/ring
  type: geometry_msgs/msg/WrenchStamped
grasp_wrench_thumb.yaml:
  topic: /grasp/wrench/thumb
  type: geometry_msgs/msg/WrenchStamped
hand_cable_excursion.yaml:
  topic: /hand/cable_excursion
  type: std_msgs/msg/Float64
hand_fingertips.yaml:
  topic: /hand/fingertips
  type: geometry_msgs/msg/PoseArray
hand_fold.yaml:
  topic: /hand/fold
  type: std_msgs/msg/Float64
hand_ik_index_target.yaml:
  topic: /hand/ik/index/target
  type: geometry_msgs/msg/PointStamped
hand_ik_joint_states.yaml:
  topic: /hand/ik/joint_states
  type: sensor_msgs/msg/JointState
hand_joint_states.yaml:
  topic: /hand/joint_states
  type: sensor_msgs/msg/JointState
hand_wrist_angle.yaml:
  topic: /hand/wrist_angle
  type: std_msgs/msg/Float64
