"""The one flattening of a grasp analysis: its verdict fields under their documented names.

:func:`result_fields` gives the fields of a :class:`~handgrasp_ros.grasp.analysis.GraspResult`
as plain Python (bool, int, str, float), named as the key-values of ``/grasp/verdict`` (the
README's topic table), the study's columns (:mod:`handgrasp_ros.study.columns`) and the batch
CSV's columns (:data:`handgrasp_ros.batch.COLUMNS`). A number that was not computed or does not
exist is NaN (the "cannot hold" tension is :data:`~handgrasp_ros.grasp.verdict.CANNOT_HOLD_N`);
the per-finger fields exist only for the fingers that have them. Its readers map it, each one
documented way:

* ``verdict_msg`` (:mod:`handgrasp_ros.ros.grasp_msgs`): key-values, NaN as ``nan``;
* ``batch.row_from_evaluation``: CSV cells, NaN as ``nan``; a finger without contact has normal
  force 0.0;
* ``study.run.candidate_row``: Parquet cells, NaN and absent as null (:func:`finite_or_none`);
* ``Candidate.to_dict`` (the plan's JSON): NaN as null.

The batch rows and a plan's candidates judge a pose also when it is over the limit: their
``cable_tension_N`` is ``required_cable_tension_N`` (the tension of the balancing forces, NaN
only when none exist), where the verdict and the study's ``cable_tension_N`` is the tension
that holds (NaN when it cannot hold). Palm frame, SI units.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from handgrasp_ros.grasp.finger_wrenches import finger_loads

if TYPE_CHECKING:
    from handgrasp_ros.grasp.analysis import GraspResult


def result_fields(result: GraspResult) -> dict[str, Any]:
    """Every verdict field of ``result`` (see the module doc):

    ``level``, ``holds``, ``reason_code``, ``reason``, ``cone_decided``, ``solver``,
    ``pyramid_reason_code`` (empty when the pyramid's was not overturned), ``equilibrium``,
    ``force_closure``, ``force_closure_margin``, ``epsilon`` (NaN: not computed), ``contacts``,
    ``sigma_min``, ``cable_tension_N`` (N; NaN: cannot hold), ``required_cable_tension_N`` (N;
    NaN: no balancing forces), ``cable_tension_ratio`` (NaN: no least-tension solution),
    ``palm_contact``, ``stability`` (``weak`` / ``produced``); with ``produced`` also
    ``weak_reason_code``, ``transmission``, ``least_pull_N`` and ``most_pull_N`` (N, the pulls
    over which the produced forces hold it; NaN: none) and ``ejects_above``; and per finger with a contact ``normal_force_<finger>_N`` (N,
    :func:`~handgrasp_ros.grasp.finger_wrenches.finger_loads`; ``palm`` too when it touches) and
    per finger with a cable ``cable_tension_<finger>_N`` (N).
    """
    eq = result.equilibrium
    d: dict[str, Any] = {
        "level": result.level,
        "holds": bool(result.holds),
        "reason_code": result.reason_code.value,
        "reason": result.reason,
        "cone_decided": result.cone_decided,
        "solver": result.solver,
        "pyramid_reason_code": "" if result.pyramid_reason_code is None else result.pyramid_reason_code.value,
        "equilibrium": bool(eq is not None and eq.feasible),
        "force_closure": bool(result.force_closure),
        "force_closure_margin": float(result.force_closure_margin),
        "epsilon": math.nan if result.epsilon is None else float(result.epsilon),
        "contacts": len(result.contacts),
        "sigma_min": float(result.sigma_min),
        "cable_tension_N": result.cable_tension_N,
        "required_cable_tension_N": result.required_cable_tension_N,
        "cable_tension_ratio": result.cable_tension_ratio,
        "palm_contact": any(c.finger == "palm" for c in result.contacts),
        "stability": result.stability,
    }
    hv = result.holding
    if hv is not None:
        d.update({
            "weak_reason_code": "" if result.weak_reason_code is None else result.weak_reason_code.value,
            "transmission": hv.transmission,
            "least_pull_N": math.nan if hv.least_pull_N is None else float(hv.least_pull_N),
            "most_pull_N": math.nan if hv.most_pull_N is None else float(hv.most_pull_N),
            "ejects_above": bool(hv.ejects_above),
        })
    normal, tension = finger_loads(result)
    d.update({f"normal_force_{f}_N": float(v) for f, v in normal.items()})
    d.update({f"cable_tension_{f}_N": float(v) for f, v in tension.items()})
    return d


def finite_or_none(x: Any) -> float | None:
    """A finite float, else None (null in JSON and Parquet)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


__all__ = ["finite_or_none", "result_fields"]
