"""ROS messages <-> the core: the only package besides :mod:`handgrasp_ros.nodes` that imports
ROS message types (``sensor_msgs``, ``geometry_msgs``, ``std_msgs``, ``shape_msgs``,
``diagnostic_msgs``, ``visualization_msgs``). It holds no physics and no rclpy node: every number
comes from the core, every node comes from :mod:`handgrasp_ros.nodes`.

* :mod:`~handgrasp_ros.ros.joint_state_msg`: ``sensor_msgs/JointState`` and the URDF joint limits check;
* :mod:`~handgrasp_ros.ros.contact_cloud`: ``/grasp/contacts`` (PointCloud2) both ways;
* :mod:`~handgrasp_ros.ros.pose_msg`: 4x4 pose <-> ``geometry_msgs/Pose``;
* :mod:`~handgrasp_ros.ros.object_msgs`: ``/grasp/object`` (Mesh) and ``/grasp/object_pose`` read and checked;
* :mod:`~handgrasp_ros.ros.grasp_msgs`: wrenches and the verdict (DiagnosticArray);
* :mod:`~handgrasp_ros.ros.markers`: RViz markers of a grasp;
* :mod:`~handgrasp_ros.ros.plan_msgs`: a grasp plan's messages;
* :mod:`~handgrasp_ros.ros.msg_yaml`, :mod:`~handgrasp_ros.ros.msg_types`: any message <-> plain dicts, classes by name;
* :mod:`~handgrasp_ros.ros.output_check`: the one check that nothing non-finite is published;
* :mod:`~handgrasp_ros.ros.input_limits`: the bounds a message may ask of a node.
"""
