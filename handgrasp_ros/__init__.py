"""handgrasp_ros: kinematics, contacts and grasp forces of a body-powered prosthetic hand.

The core (every module outside :mod:`handgrasp_ros.nodes`) never imports rclpy.
"""

__version__ = "0.1.0"
