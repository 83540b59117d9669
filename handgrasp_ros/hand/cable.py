"""The cable (body power): wrist flexion or cable excursion -> fold s -> joint angles.

Defaults of Hwang 2025: ``theta_mcp = (pi/2) s``, ``theta_pip = 0.75 theta_mcp``,
``theta_dip = 0.70 theta_pip``. Wrist flexion pulls the cable by
``x = wrist_lever_arm * angle``; ``s = x / full_fold_excursion``, clamped to
[0, 1] — and the clamping is reported in the returned :class:`FoldCommand`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from handgrasp_ros.exceptions import CableInputError, JointStateError
from handgrasp_ros.hand.config import HandConfig


@dataclass(frozen=True)
class FoldCommand:
    """A fold derived from a body input.

    Attributes:
        s: the fold in [0, 1] that the hand is given.
        s_unclamped: the fold the input asked for before clamping.
        clamped: True when ``s != s_unclamped``.
        excursion: the cable excursion of the input, m.
    """

    s: float
    s_unclamped: float
    clamped: bool
    excursion: float


class CableModel:
    """Maps body input to fold, and fold to joint angles, for one hand."""

    def __init__(self, config: HandConfig) -> None:
        self.config = config
        self._ratios = {f.name: f.joint_per_fold for f in config.fingers}
        self._slices: dict[str, slice] = {}
        i = 0
        for f in config.fingers:
            self._slices[f.name] = slice(i, i + f.n_joints)
            i += f.n_joints
        self.n_joints = i
        lo, hi = config.wrist_angle_range
        self.excursion_range = (config.wrist_lever_arm * lo, config.wrist_lever_arm * hi)

    # -- body input -> fold ------------------------------------------------------------
    def fold_from_wrist_angle(self, angle: float) -> FoldCommand:
        """Fold for a wrist flexion angle (rad); raises :class:`CableInputError` when unphysical."""
        angle = _finite(angle, "wrist angle", "rad")
        lo, hi = self.config.wrist_angle_range
        if not lo <= angle <= hi:
            raise CableInputError(f"wrist angle {angle:.6g} rad is outside the physical range [{lo:.6g}, {hi:.6g}] rad")
        return self._fold(self.config.wrist_lever_arm * angle)

    def fold_from_excursion(self, excursion: float) -> FoldCommand:
        """Fold for a cable excursion (m); raises :class:`CableInputError` when unphysical."""
        x = _finite(excursion, "cable excursion", "m")
        lo, hi = self.excursion_range
        if not lo <= x <= hi:
            raise CableInputError(f"cable excursion {x:.6g} m is outside the physical range [{lo:.6g}, {hi:.6g}] m")
        return self._fold(x)

    def _fold(self, x: float) -> FoldCommand:
        s_raw = x / self.config.full_fold_excursion
        s = min(1.0, max(0.0, s_raw))
        return FoldCommand(s=s, s_unclamped=s_raw, clamped=s != s_raw, excursion=x)

    def wrist_angle_for_fold(self, s: float) -> float:
        """Wrist angle (rad) that commands fold s."""
        return s * self.config.full_fold_excursion / self.config.wrist_lever_arm

    # -- fold -> joint angles -------------------------------------------------------
    def joint_per_fold(self, finger: str) -> np.ndarray:
        """dtheta/ds of one finger (rad per unit fold), MCP first."""
        return self._ratios[finger]

    def finger_joint_angles(self, finger: str, s: float) -> np.ndarray:
        """Joint angles (rad) of one finger at fold s: theta = (dtheta/ds) s."""
        return self._ratios[finger] * float(s)

    def joint_angles(self, s: float | Sequence[float] | Mapping[str, float]) -> np.ndarray:
        """All joint angles (rad) in :attr:`HandConfig.joint_names` order.

        ``s`` is one fold for the whole hand, a sequence of one fold per finger
        (config finger order), or a mapping finger -> fold.
        """
        q = np.empty(self.n_joints)
        per_finger = self._per_finger(s)
        for f in self.config.fingers:
            q[self._slices[f.name]] = self._ratios[f.name] * per_finger[f.name]
        return q

    def finger_slice(self, finger: str) -> slice:
        """Where a finger's joints sit in the all-joints vector."""
        return self._slices[finger]

    def fold_from_joint_angles(self, finger: str, theta: Sequence[float]) -> tuple[float, float]:
        """The fold best explaining a finger's joint angles, and the residual (rad).

        Least squares on the cam line: ``s = r.theta / r.r`` with r = dtheta/ds.
        """
        r = self._ratios[finger]
        th = np.asarray(theta, dtype=float)
        if th.shape != r.shape or not np.all(np.isfinite(th)):
            raise JointStateError(f"{finger}: expected {r.size} finite joint angles, got {list(np.atleast_1d(th))}")
        s = float(r @ th / (r @ r))
        return s, float(np.linalg.norm(th - r * s))

    def _per_finger(self, s: float | Sequence[float] | Mapping[str, float]) -> dict[str, float]:
        names = self.config.finger_names
        if isinstance(s, Mapping):
            return {n: float(s[n]) for n in names}
        if np.ndim(s) == 0:
            return {n: float(s) for n in names}
        vals = list(s)  # type: ignore[arg-type]
        if len(vals) != len(names):
            raise JointStateError(f"expected one fold per finger ({len(names)}), got {len(vals)}")
        return dict(zip(names, (float(v) for v in vals)))


def _finite(value: float, what: str, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise CableInputError(f"{what} must be a number in {unit}, got {value!r}") from None
    if not math.isfinite(v):
        raise CableInputError(f"{what} is not finite ({v}); expected a value in {unit}")
    return v
