"""Grasp analysis core (pure numpy/scipy/OSQP; never imports rclpy).

Conventions: palm frame, SI units; contact normals point INTO the object; wrenches
are [force; torque about the object centroid] applied TO the object.
"""

from handgrasp_ros.grasp.analysis import ContactForce, GraspResult, analyse_grasp
from handgrasp_ros.grasp.contact_frame import contact_basis
from handgrasp_ros.grasp.equilibrium import gravity_wrench
from handgrasp_ros.grasp.grasp_map import grasp_map
from handgrasp_ros.grasp.verdict import ReasonCode

__all__ = [
    "ContactForce",
    "GraspResult",
    "ReasonCode",
    "analyse_grasp",
    "contact_basis",
    "grasp_map",
    "gravity_wrench",
]
