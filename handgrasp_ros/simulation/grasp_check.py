"""The dynamic check of one evaluated grasp at the pull the suite reports (or a given one)."""

from __future__ import annotations

from handgrasp_ros.evaluation import GraspEvaluation
from handgrasp_ros.grasp.transmission import finger_tensions, transmission_shares
from handgrasp_ros.holding import transmission_of
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.simulation.mjcf import SimOptions
from handgrasp_ros.simulation.protocol import Protocol, SimulationResult, simulate_grasp


def tensions_for(kin: HandKinematics, evaluation: GraspEvaluation, pull_N: float | None = None,
                 transmission: str | None = None) -> tuple[float, dict[str, float]]:
    """The wearer's pull and the per-finger tensions to simulate, N.

    Without ``pull_N``, what the verdict reports: with ``stability: produced`` the pull it tells
    the wearer through its transmission (``result.holding``; the wearer's maximum where none
    holds); with ``weak`` the least-tension solution's own tensions (their sum is the pull; the
    wearer's maximum through the transmission where there is none). With ``pull_N`` the
    transmission (``transmission``, else the settings') splits it (``independent``: in the
    least-tension solution's proportions).
    """
    result = evaluation.result
    least = result.tension.tensions_N if result.tension is not None and result.tension.feasible else {}
    kind = transmission or transmission_of(kin, evaluation.settings)
    p_max = evaluation.settings.wearer_max_cable_force_N
    if pull_N is None:
        hv = result.holding
        if hv is not None:
            pull = hv.pull_N if hv.pull_N is not None else p_max
            return float(pull), finger_tensions(hv.shares if transmission is None else
                                                transmission_shares(kin.config, kind, least), pull)
        if least and result.holds:
            return float(sum(least.values())), {f: float(least.get(f, 0.0)) for f in kin.config.finger_names}
        pull_N = p_max
    return float(pull_N), finger_tensions(transmission_shares(kin.config, kind, least), pull_N)


def simulate_evaluation(kin: HandKinematics, evaluation: GraspEvaluation, pull_N: float | None = None,
                        transmission: str | None = None, protocol: Protocol = Protocol()) -> tuple[float, SimulationResult]:
    """Simulate ``evaluation``'s grasp (its object, pose, friction and gravity) at a pull (see
    :func:`tensions_for`); the fingers start near the suite's first contacts."""
    pull, tensions = tensions_for(kin, evaluation, pull_N, transmission)
    s = evaluation.settings
    opts = SimOptions(mu=s.mu, gravity_direction=tuple(s.gravity_direction),
                      condim=4 if s.model == "soft_finger" else 3)
    return pull, simulate_grasp(kin, evaluation.object, tensions, opts, protocol, start_folds=evaluation.folds)
