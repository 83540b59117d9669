"""The dynamic check of one evaluated grasp at the pull the suite reports (or a given one)."""

from __future__ import annotations

from handgrasp_ros.evaluation import GraspEvaluation
from handgrasp_ros.grasp.transmission import finger_tensions, transmission_shares
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.simulation.mjcf import SimOptions
from handgrasp_ros.simulation.protocol import Protocol, SimulationResult, simulate_grasp


def tensions_for(kin: HandKinematics, evaluation: GraspEvaluation, pull_N: float | None = None,
                 transmission: str | None = None) -> tuple[float, dict[str, float]]:
    """The wearer's pull and the per-finger tensions to simulate, N.

    Without ``pull_N``: ``independent`` uses the least-tension solution's tensions (their sum is
    the pull); ``whippletree`` the least pull at which the hand's produced forces hold
    (``result.holding``, with ``stability: produced``) or, when none, the wearer's maximum. With ``pull_N`` the transmission's
    shares split it (``independent``: in the least-tension solution's proportions).
    """
    result = evaluation.result
    least = result.tension.tensions_N if result.tension is not None and result.tension.feasible else {}
    kind = transmission or kin.config.transmission
    shares = transmission_shares(kin.config, kind, least)
    if pull_N is None:
        if kind == "independent" and least:
            return float(sum(least.values())), {f: float(least.get(f, 0.0)) for f in kin.config.finger_names}
        produced = result.holding
        pull_N = (produced.pull_N if produced is not None and produced.pull_N is not None
                  else evaluation.settings.wearer_max_cable_force_N)
    return float(pull_N), finger_tensions(shares, pull_N)


def simulate_evaluation(kin: HandKinematics, evaluation: GraspEvaluation, pull_N: float | None = None,
                        transmission: str | None = None, protocol: Protocol = Protocol()) -> tuple[float, SimulationResult]:
    """Simulate ``evaluation``'s grasp (its object, pose, friction and gravity) at a pull (see
    :func:`tensions_for`); the fingers start near the suite's first contacts."""
    pull, tensions = tensions_for(kin, evaluation, pull_N, transmission)
    s = evaluation.settings
    opts = SimOptions(mu=s.mu, gravity_direction=tuple(s.gravity_direction),
                      condim=4 if s.model == "soft_finger" else 3)
    return pull, simulate_grasp(kin, evaluation.object, tensions, opts, protocol, start_folds=evaluation.folds)
