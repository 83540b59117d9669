"""handgrasp_ros: kinematics, contacts and grasp forces of a body-powered prosthetic hand.

The core (every module outside :mod:`handgrasp_ros.nodes`) never imports rclpy.

"Hwang 2025" in the comments is the notebook the project grew from: Hwang 2025, Wolfram
Community, "Helping hand to Africa: prosthetic hand's kinetic movement & force-closure grasping
analysis" (its hand dimensions, tendon cam, random polyhedra, grid first contact and
least-norm equilibrium QP). The design, with every equation: docs/design.md.
"""

__version__ = "0.1.0"
