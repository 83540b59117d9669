"""Coupled solve: the fold s in [0, 1] whose fingertip comes closest to a target.

The real hand has one cable per finger, so a finger can only take the configurations of
its cam line ``theta(s) = (dtheta/ds) s``. The tip traces a curve in the finger plane;
this module finds the point of that curve nearest a target (palm frame, m): a coarse scan
over s (so a curve that passes near the target twice cannot trap the search in the wrong
local minimum) followed by a bounded 1-D minimisation (golden section / Brent,
``scipy.optimize.minimize_scalar(method="bounded")``) of the squared distance on the
bracket around the best sample. Targets off the finger plane count with their full 3-D
distance (the curve lies in the plane).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.config import HandConfig, load_hand_config
from handgrasp_ros.kinematics.fabrik import finger_chains


@dataclass(frozen=True)
class FoldResult:
    """The fold of one finger nearest a target.

    Attributes:
        s: fold in [0, 1].
        angles: the finger's joint angles at ``s``, rad (MCP first).
        tip: fingertip position at ``s``, palm frame, m.
        distance: distance from ``tip`` to the target, m (3-D, including any off-plane part).
        finger: finger name.
    """

    s: float
    angles: tuple[float, ...]
    tip: tuple[float, float, float]
    distance: float
    finger: str


class CoupledSolver:
    """Nearest fold per finger.

    Args:
        config: the hand description (default: the package's).
        scan: number of coarse samples of s in [0, 1] before the bounded minimisation.
        xatol: absolute tolerance on s of the bounded minimisation.
    """

    def __init__(self, config: HandConfig | None = None, scan: int = 65, xatol: float = 1e-12) -> None:
        self.config = config if config is not None else load_hand_config()
        self.chains, declined = finger_chains(self.config)
        if declined:
            raise HandgraspError("; ".join(declined.values()))
        self.ratios = {f.name: tuple(float(r) for r in f.joint_per_fold) for f in self.config.fingers}
        self.scan = int(scan)
        self.xatol = float(xatol)
        s = np.linspace(0.0, 1.0, self.scan)
        self._s_grid = s
        # cam-line tips in the finger plane at the scan samples, (scan,) each
        self._grid: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for f in self.config.fingers:
            L = np.asarray(self.chains[f.name].L)
            phi = np.cumsum(np.outer(s, f.joint_per_fold), axis=1)
            self._grid[f.name] = ((L * np.cos(phi)).sum(1), (L * np.sin(phi)).sum(1))

    def angles(self, finger: str, s: float) -> tuple[float, ...]:
        """Joint angles (rad) of ``finger`` at fold ``s``, clamped to the joint limits."""
        c = self.chains[finger]
        return c.clamp([r * s for r in self.ratios[finger]])

    def solve(self, finger: str, target: Sequence[float]) -> FoldResult:
        """The fold in [0, 1] whose tip is nearest ``target`` (palm frame, m)."""
        if finger not in self.chains:
            raise HandgraspError(f"unknown finger '{finger}' (known: {', '.join(self.chains)})")
        c = self.chains[finger]
        tu, tw, y = c.to_plane(target)
        if not (math.isfinite(tu) and math.isfinite(tw) and math.isfinite(y)):
            raise HandgraspError(f"fold target {list(target)} is not finite")
        U, W = self._grid[finger]
        d2 = (U - tu) ** 2 + (W - tw) ** 2
        i = int(np.argmin(d2))
        h = 1.0 / (self.scan - 1)

        def f(s: float) -> float:
            u, w = c.tip_plane(self.angles(finger, s))
            return (u - tu) ** 2 + (w - tw) ** 2

        a, b = max(0.0, self._s_grid[i] - h), min(1.0, self._s_grid[i] + h)
        res = minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": self.xatol, "maxiter": 200})
        s = float(res.x)
        # the bounded method never evaluates the end points: keep them when they are better
        for cand in (a, b, float(self._s_grid[i])):
            if f(cand) < f(s):
                s = cand
        th = self.angles(finger, s)
        u, w = c.tip_plane(th)
        return FoldResult(s=s, angles=th, tip=c.to_palm(u, w), distance=math.sqrt((u - tu) ** 2 + (w - tw) ** 2 + y * y),
                          finger=finger)
