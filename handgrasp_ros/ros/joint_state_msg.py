"""Joint angles -> ``sensor_msgs/JointState`` (:func:`make_joint_state`), and the URDF joint-limit
check (:class:`JointLimits`) of every node that takes a joint state (kinematics_node,
contact_node, grasp_node).

Reading one is the core's: :meth:`HandKinematics.angles_from_named
<handgrasp_ros.kinematics.model.HandKinematics.angles_from_named>` checks the names, the
lengths and that every value is finite (``require_all=False`` for kinematics_node's partial
updates). The limits are checked here because they are a bound on what a message may ask,
with a round-off tolerance (:data:`LIMIT_TOLERANCE_RAD`), not part of the kinematics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from sensor_msgs.msg import JointState

from handgrasp_ros.hand.config import HandConfig

#: Round-off allowed beyond a URDF joint limit, rad. The suite's own joint states sit inside
#: the limits by construction (the cam is checked against them when the hand config loads);
#: a value converted through float32 or degrees by another program may land a few 1e-8 rad
#: outside, and 1e-6 rad moves a 0.1 m finger by 0.1 um. Anything further out is unphysical.
LIMIT_TOLERANCE_RAD = 1e-6


def make_joint_state(names: Sequence[str], positions: np.ndarray, stamp, frame_id: str = "") -> JointState:
    """A JointState of ``names`` at ``positions`` (rad), stamped ``stamp`` (builtin_interfaces/Time)."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = [float(x) for x in positions]
    return msg


class JointLimits:
    """The URDF joint limits ``lower <= theta <= upper`` (rad) of a hand, by joint name."""

    def __init__(self, config: HandConfig, tolerance: float = LIMIT_TOLERANCE_RAD) -> None:
        self.tolerance = float(tolerance)
        self.limits: dict[str, tuple[float, float]] = {
            n: (float(lo), float(hi)) for f in config.fingers for n, (lo, hi) in zip(f.joint_names, f.joint_limits)}

    def violation(self, names: Sequence[str], positions: Sequence[float]) -> str | None:
        """The reason a joint state lies outside the limits (beyond ``tolerance``), or None.

        Names the joint limits do not know and non-finite values are left to the caller's own
        checks (they are reported there with their own reason)."""
        tol = self.tolerance
        out = []
        for n, p in zip(names, positions):
            lim = self.limits.get(n)
            if lim is None or not math.isfinite(p):
                continue
            lo, hi = lim
            if p < lo - tol or p > hi + tol:
                out.append(f"{n} = {p:.6g} rad not in [{lo:.6g}, {hi:.6g}]")
        if not out:
            return None
        return f"outside the URDF joint limits (tolerance {tol:g} rad): {'; '.join(out)}"
