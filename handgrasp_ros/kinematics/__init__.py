"""Kinematics of the hand: Pinocchio FK and Jacobians (the reference model, ``model``), fold
Jacobians on the planar finger chains (:mod:`handgrasp_ros.hand.chain`), FABRIK IK
(``fabrik``), Pinocchio damped least squares as the reference IK (``dls``) and the fold nearest
a target (``coupled``)."""

from handgrasp_ros.kinematics.model import HandKinematics

__all__ = ["HandKinematics"]
