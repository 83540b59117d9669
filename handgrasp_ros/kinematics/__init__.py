"""Forward kinematics, Jacobians and inverse kinematics of the hand (Pinocchio)."""

from handgrasp_ros.kinematics.model import HandKinematics

__all__ = ["HandKinematics"]
