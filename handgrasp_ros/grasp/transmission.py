"""How the wearer's one pull reaches the fingers' cables.

A body-powered hand has one input, the wearer's pull ``P`` (N, at the wrist). The transmission
splits it into the fingers' cable tensions ``T_i``:

* ``whippletree``: fixed shares, ``T_i = sigma_i P`` with ``sum sigma_i = 1`` (equal by default): a
  balance-bar / differential tree, and the model of a printed Raptor's tensioner block, where
  every finger's string is tied to one block that the wrist pulls (the block's strings are not
  stiff enough, over a few millimetres, to let one finger take the whole pull);
* ``independent``: every finger's tension free (the least-tension problem of
  :mod:`~handgrasp_ros.grasp.cable_tension` picks them): no mechanism does this, so a grasp that
  needs it is a lower bound on the pull, kept for comparison.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.hand.config import TRANSMISSIONS, HandConfig


def transmission_shares(config: HandConfig, kind: str | None = None,
                        least_tensions_N: Mapping[str, float] | None = None) -> dict[str, float]:
    """Per finger its fraction of the wearer's pull (sum 1).

    Args:
        config: the hand (its ``transmission`` and ``transmission_shares``).
        kind: overrides the config's transmission.
        least_tensions_N: for ``independent``, the least-tension solution's per-finger tensions,
            whose proportions are the shares (all equal when they are all 0).
    """
    kind = kind or config.transmission
    fingers: Sequence[str] = config.finger_names
    if kind not in TRANSMISSIONS:
        raise GraspInputError(f"transmission must be one of {', '.join(TRANSMISSIONS)}, got {kind!r}")
    if kind == "whippletree":
        given = dict(config.transmission_shares)
        return {f: float(given[f]) for f in fingers} if given else {f: 1.0 / len(fingers) for f in fingers}
    T = {f: max(0.0, float((least_tensions_N or {}).get(f, 0.0))) for f in fingers}
    total = sum(T.values())
    return {f: t / total for f, t in T.items()} if total > 0 else {f: 1.0 / len(fingers) for f in fingers}


def finger_tensions(shares: Mapping[str, float], pull_N: float) -> dict[str, float]:
    """``T_i = sigma_i P`` (N)."""
    return {f: s * float(pull_N) for f, s in shares.items()}
