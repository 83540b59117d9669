"""Forward kinematics and Jacobians of the hand (Pinocchio), inverse kinematics (constrained FABRIK, DLS)."""

from handgrasp_ros.kinematics.model import HandKinematics

__all__ = ["HandKinematics"]
