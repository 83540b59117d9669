"""Grasp planning (no rclpy): how to present an object so the hand holds it with the least pull.

    from handgrasp_ros.planning import plan_grasps, PlanOptions
    plan = plan_grasps(kin, obj, GraspSettings(gravity_direction=(0, -1, 0)), budget=500)
    plan.best.pose, plan.best.tension_N, plan.best.hold_probability, plan.reason
"""

from handgrasp_ros.planning.candidate import Candidate, rank_key
from handgrasp_ros.planning.planner import GraspPlan, PlanOptions, plan_grasps, pose_distance
from handgrasp_ros.planning.robustness import HoldProbability, hold_probability

__all__ = ["Candidate", "GraspPlan", "HoldProbability", "PlanOptions", "hold_probability", "plan_grasps",
           "pose_distance", "rank_key"]
