"""Built-in fold profiles for demos: the fold s(t) a cable_node plays without input."""

from __future__ import annotations

import math

from handgrasp_ros.exceptions import CableInputError

PROFILES = ("hold", "ramp", "sine")


def fold_profile(name: str, t: float, period: float, amplitude: float) -> float:
    """Fold at time t (s) of a profile, in [0, 1].

    ``hold``: s = amplitude. ``ramp``: closes from 0 to ``amplitude`` over one
    ``period`` and holds. ``sine``: s = amplitude (1 - cos(2 pi t / period)) / 2.
    """
    if name not in PROFILES:
        raise CableInputError(f"unknown profile '{name}' (choose {', '.join(PROFILES)})")
    if not (math.isfinite(period) and period > 0):
        raise CableInputError(f"profile period must be > 0 s, got {period}")
    if not (math.isfinite(amplitude) and 0.0 <= amplitude <= 1.0):
        raise CableInputError(f"profile amplitude must be a fold in [0, 1], got {amplitude}")
    if name == "hold":
        return amplitude
    if name == "ramp":
        return amplitude * min(max(t / period, 0.0), 1.0)
    return amplitude * 0.5 * (1.0 - math.cos(2.0 * math.pi * t / period))
