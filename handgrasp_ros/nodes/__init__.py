"""The rclpy nodes (one module each, with its ``main()``) and the plumbing only nodes use.

Nodes: :mod:`~handgrasp_ros.nodes.cable_node`, :mod:`~handgrasp_ros.nodes.kinematics_node`,
:mod:`~handgrasp_ros.nodes.contact_node`, :mod:`~handgrasp_ros.nodes.grasp_node`,
:mod:`~handgrasp_ros.nodes.rerun_node`, :mod:`~handgrasp_ros.nodes.grasp_planner_node`,
:mod:`~handgrasp_ros.nodes.bag_recorder`, :mod:`~handgrasp_ros.nodes.bag_player`.

Plumbing (rclpy runtime, used by nodes only): :mod:`~handgrasp_ros.nodes.node_main` (init, spin,
stop), :mod:`~handgrasp_ros.nodes.stop_signal`, :mod:`~handgrasp_ros.nodes.parameters` (typed
descriptors), :mod:`~handgrasp_ros.nodes.object_params` and :mod:`~handgrasp_ros.nodes.object_input`
(the object as parameters, followed from its owner), :mod:`~handgrasp_ros.nodes.qos`,
:mod:`~handgrasp_ros.nodes.input_queue` (a stage's worker thread),
:mod:`~handgrasp_ros.nodes.bad_input` (log once, count, drop).

Nodes hold no physics (the core computes every number) and convert messages through
:mod:`handgrasp_ros.ros`.
"""
