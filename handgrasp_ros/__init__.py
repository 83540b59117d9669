"""handgrasp_ros: kinematics, contacts and grasp forces of a body-powered prosthetic hand.

Layers (imports point down only; ``tests/test_layering.py`` checks them):
:mod:`handgrasp_ros.tools` (programs: the demo, the example maker) -> :mod:`handgrasp_ros.nodes`
(the rclpy nodes) -> :mod:`handgrasp_ros.ros` (ROS messages <-> the core) -> the core (every
other module), which imports neither rclpy nor a ROS message package.

"Hwang 2025" in the comments is the notebook the project grew from: Hwang 2025, Wolfram
Community, "Helping hand to Africa: prosthetic hand's kinetic movement & force-closure grasping
analysis" (its hand dimensions, tendon cam, random polyhedra, grid first contact and
least-norm equilibrium QP). The design, with every equation: docs/design.md.
"""

__version__ = "0.1.0"
