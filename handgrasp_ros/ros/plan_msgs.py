"""A grasp plan as standard ROS messages (grasp_planner_node), palm frame, SI units.

* poses: ``geometry_msgs/PoseArray``, ranked: ``T_palm_object`` of each candidate;
* scores: ``std_msgs/Float64MultiArray``, one row per candidate, columns :data:`SCORE_COLUMNS`
  (named in the layout's second dimension label, comma-separated); NaN where not computed;
* verdicts: ``diagnostic_msgs/DiagnosticArray``, one status per candidate (name ``plan/<rank>``,
  level :func:`~handgrasp_ros.grasp.verdict.plan_level`: OK when it holds in limit, else ERROR;
  message = its verdict reason) with key-values, among them ``hold_probability`` (from fresh
  draws) and ``hold_probability_ci95`` (its 95 % interval, ``lo hi``), ``worst_tension_N`` (the
  pull a wearer needs to be safe) and ``contact_forces_N`` (the forces behind the reported pull,
  ``link fx fy fz`` per contact, ``; ``-separated, palm frame; empty when it does not hold);
* the best candidate's stopped hand: ``sensor_msgs/JointState``.
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray, PoseStamped
from std_msgs.msg import Float64MultiArray, Header, MultiArrayDimension

from handgrasp_ros.grasp import verdict
from handgrasp_ros.planning import GraspPlan
from handgrasp_ros.ros.grasp_msgs import LEVELS, key_value
from handgrasp_ros.ros.pose_msg import pose_msg

#: Columns of /grasp/plan/scores.
SCORE_COLUMNS = ("total_tension_N", "tension_ratio", "hold_probability", "epsilon")


def poses_msg(plan: GraspPlan, header: Header) -> PoseArray:
    return PoseArray(header=header, poses=[pose_msg(c.pose) for c in plan.candidates])


def pose_stamped_msg(T: np.ndarray, header: Header) -> PoseStamped:
    return PoseStamped(header=header, pose=pose_msg(T))


def _nan(v) -> float:
    return math.nan if v is None else float(v)


def scores_msg(plan: GraspPlan) -> Float64MultiArray:
    rows = [[c.tension_N, _nan(c.tension_ratio),
             _nan(c.hold_probability), _nan(c.epsilon)] for c in plan.candidates]
    n, m = len(rows), len(SCORE_COLUMNS)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label="candidates", size=n, stride=n * m),
                      MultiArrayDimension(label=",".join(SCORE_COLUMNS), size=m, stride=m)]
    msg.data = [v for r in rows for v in r]
    return msg


def verdicts_msg(plan: GraspPlan, header: Header, object_keys=()) -> DiagnosticArray:
    """One status per candidate; ``object_keys``: the identity of the object planned
    (``object_revision``, ``object_id``), in every status."""
    out = DiagnosticArray(header=header)
    for i, c in enumerate(plan.candidates):
        d = c.to_dict()
        st = DiagnosticStatus(level=LEVELS[verdict.plan_level(c.holds)], name=f"plan/{i + 1}", message=d["reason"],
                              hardware_id=plan.object_name)
        values = {"rank": i + 1, "holds": c.holds, "admissible": c.admissible, "reason_code": d["reason_code"],
                  "cable_tension_N": _nan(d["cable_tension_N"]), "cable_tension_ratio": _nan(d["cable_tension_ratio"]),
                  "hold_probability": _nan(d["hold_probability"]),
                  "hold_probability_ci95": "nan nan" if d["hold_probability_ci95"] is None
                  else " ".join(f"{v:.6f}" for v in d["hold_probability_ci95"]),
                  "worst_tension_N": _nan(d["worst_tension_N"]),
                  "contact_forces_N": "" if d["contact_forces"] is None else "; ".join(
                      f"{f['link']} " + " ".join(f"{v:.6g}" for v in f["force_N"]) for f in d["contact_forces"]),
                  "epsilon": _nan(d["epsilon"]), "force_closure": d["force_closure"], "contacts": d["num_contacts"],
                  "position_m": " ".join(f"{v:.6f}" for v in d["position_m"]),
                  "orientation_rpy_rad": " ".join(f"{v:.6f}" for v in d["rpy_rad"]),
                  "plan_holds": plan.holds, "plan_reason": plan.reason, **dict(object_keys)}
        st.values = [key_value(k, v) for k, v in values.items()]
        out.status.append(st)
    return out


def summary(plan: GraspPlan) -> str:
    """One line: what the plan found (the Trigger response's message)."""
    b = plan.best
    head = f"{plan.object_name}: {plan.evaluations} poses + {plan.robust_evaluations} samples in {plan.time_s:.2f} s; "
    if plan.holds and b is not None:
        x, y, z = (float(v) for v in b.pose[:3, 3])
        return head + f"best at [{x:.4f}, {y:.4f}, {z:.4f}] m: {plan.reason}"
    return head + f"nothing holds: {plan.reason}"
