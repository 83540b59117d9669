"""``sensor_msgs/JointState`` <-> joint angles: :func:`make_joint_state`, and the one reader of
every node that takes a joint state (kinematics_node, contact_node, grasp_node, rerun_node),
:class:`JointStateReader`.

A message is refused (:class:`JointStateRejected`, with the kind of fault and the reason) when
an array has the wrong length (``position`` one value per name; ``velocity`` and ``effort``
empty or one value per name, as sensor_msgs/JointState defines them), a name is unknown or
repeated, a value is not finite, a joint is missing (unless partial updates are allowed) or an
angle lies outside the URDF joint limits beyond a round-off tolerance
(:data:`LIMIT_TOLERANCE_RAD`). Names, position lengths and finiteness are the core's check
(:meth:`HandKinematics.angles_from_named
<handgrasp_ros.kinematics.model.HandKinematics.angles_from_named>`); the other arrays and the
limits are checked here because they are bounds on what a message may carry, not kinematics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from sensor_msgs.msg import JointState

from handgrasp_ros.exceptions import JointStateError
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


class JointStateRejected(JointStateError):
    """A joint-state message that cannot be used; ``kind`` names the class of fault (one log
    line per kind: ``wrong array lengths``, ``unknown joint names``, ``repeated joint names``,
    ``non-finite``, ``missing joints``, ``empty``, ``outside the joint limits``)."""

    def __init__(self, kind: str, reason: str) -> None:
        super().__init__(reason)
        self.kind = kind


class JointStateReader:
    """Reads a JointState into joint angles (rad, suite joint order) with every check above.

    ``kin``: the node's :class:`~handgrasp_ros.kinematics.model.HandKinematics`; ``limits``: its
    :class:`JointLimits`. ``partial``: a message may name a subset of the joints (kinematics_node
    merges such updates; the joints it does not name are 0 in the result).
    """

    def __init__(self, kin, limits: JointLimits, *, partial: bool = False) -> None:
        self.kin = kin
        self.limits = limits
        self.partial = partial
        self._known = frozenset(kin.joint_names)

    def angles(self, msg: JointState) -> np.ndarray:
        """The message's angles; raises :class:`JointStateRejected` with the reason."""
        names, positions = list(msg.name), list(msg.position)
        n = len(names)
        if not names:
            raise JointStateRejected("empty", "no joint names")
        wrong = [f"{len(a)} {plural}" for plural, a, may_be_empty in
                 (("positions", positions, False), ("velocities", msg.velocity, True), ("efforts", msg.effort, True))
                 if len(a) != n and not (may_be_empty and len(a) == 0)]
        if wrong:
            raise JointStateRejected("wrong array lengths",
                                     f"{n} joint names but {', '.join(wrong)} (position: one value per name; "
                                     f"velocity, effort: none or one per name)")
        if len(set(names)) != n:
            raise JointStateRejected("repeated joint names", f"repeated joint names in {names}")
        try:
            angles = self.kin.angles_from_named(names, positions, require_all=not self.partial)
        except JointStateError as e:
            kind = ("unknown joint names" if any(x not in self._known for x in names) else
                    "non-finite" if not all(math.isfinite(p) for p in positions) else "missing joints")
            raise JointStateRejected(kind, str(e)) from None
        if why := self.limits.violation(names, positions):
            raise JointStateRejected("outside the joint limits", why)
        return angles
