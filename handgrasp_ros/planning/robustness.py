"""Hold probability of a presentation (Dex-Net style robustness, for the body-powered wearer).

The wearer presents the object by moving the arm, so a planned pose is met only roughly. The
hold probability of a presentation ``(c, R)`` is the fraction of ``N`` perturbed presentations
that still hold within the fatigue-free cable limit (Mahler et al. 2017, Dex-Net 2.0: robust
quality = probability of success under pose and friction noise):

* ``c' = c + dp``, ``dp ~ N(0, sigma_p^2 I)`` (m, palm frame);
* ``R' = exp([w]x) R``, ``w ~ N(0, sigma_r^2 I)`` (rad, palm frame, about the centre of mass);
* ``mu' = mu + dmu`` clipped to mu's range [0, 10] (:mod:`handgrasp_ros.settings`),
  ``dmu ~ N(0, sigma_mu^2)``.

**Push-out.** A perturbed presentation that would overlap the palm or the thumb is first pushed
out of them (:func:`~handgrasp_ros.planning.geometry.repair`, as a palm pushes an object back:
the centre of mass moves along -z until the object's hull is below the palm's surface, then,
where the hull reaches the thumb's y and z span, along +x until it is in front of the thumb; 0.3 mm
clearance, the rotation kept), then
judged; one still overlapping the open hand counts as not holding. With ``push_out=False``
(the raw mode) every sample is judged where it falls, so one that overlaps the hand counts as
not holding. Draws are seeded: the same arguments give the same probability. Also reported:
the worst (largest) tension among the perturbed presentations that hold, N (the pull a wearer
needs to be safe), and the 95 % Wilson score interval of the probability.

**An honest number.** A probability estimated from the samples that *chose* a candidate is
biased high (the winner is the one whose draws were lucky). The planner ranks on one set of
draws and reports, for the candidates it keeps, a second, independent set
(:func:`fresh_seed`): the reported value is then an unbiased estimate of the candidate's hold
probability.

With ``stability: produced`` a perturbed presentation holds when the forces the hand produces
hold it at the pull the presentation's own verdict tells the wearer (the wearer pulls what they
were told, whatever the presentation turned out to be): its weak analysis gives the contacts,
one solve of :func:`~handgrasp_ros.holding.forces_at_pull` the verdict (a pull scan per sample
would cost ~10x more).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from handgrasp_ros.exceptions import PlanningError
from handgrasp_ros.grasp.verdict import MIN_GRASP_CONTACTS
from handgrasp_ros.holding import forces_at_pull
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.planning.candidate import Candidate, evaluate_presentation
from handgrasp_ros.planning.geometry import GraspRegion, ObjectShape, grasp_region, object_shape, repair
from handgrasp_ros.settings import DEFAULTS, SPECS, GraspSettings

#: Largest friction coefficient a perturbed presentation is judged with (mu's range).
MU_HIGH: float = float(SPECS["mu"].high)


@dataclass(frozen=True)
class HoldProbability:
    """Result of :func:`hold_probability`.

    Attributes:
        probability: fraction of the samples that hold within the limit, in [0, 1].
        samples: N.
        holding: how many held.
        worst_tension_N: largest tension among those that held, N (None: none held).
        tensions_N: the tension of every sample (NaN where it did not hold physically:
            :data:`~handgrasp_ros.grasp.verdict.CANNOT_HOLD_N`).
        interval_95: the 95 % Wilson score interval of ``probability``.
    """

    probability: float
    samples: int
    holding: int
    worst_tension_N: float | None
    tensions_N: tuple[float, ...]
    interval_95: tuple[float, float] = (0.0, 1.0)


#: Seed offset of the fresh draws a reported probability is estimated from (far from the
#: selection draws ``seed + i`` of a plan's candidates).
FRESH_SEED_OFFSET: int = 1_000_003


def fresh_seed(seed: int) -> int:
    """The seed of the draws that report a probability whose candidate was chosen on ``seed``'s
    draws: independent of them (module doc)."""
    return int(seed) + FRESH_SEED_OFFSET


def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion ``k / n`` (95 % for the default ``z``):
    ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)``; it stays inside [0, 1] and is
    not empty at ``k = 0`` or ``k = n`` (Wilson 1927)."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    zz = z * z
    centre = p + zz / (2 * n)
    half = z * math.sqrt(p * (1.0 - p) / n + zz / (4 * n * n))
    d = 1.0 + zz / n
    return (max(0.0, (centre - half) / d), min(1.0, (centre + half) / d))


def _check_sigma(name: str, v: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not math.isfinite(v) or v < 0:
        raise PlanningError(f"{name} must be a finite number >= 0, got {v!r}")
    return float(v)


def hold_probability(kin, obj: GraspObject, presentation: Candidate, settings: GraspSettings = DEFAULTS,
                     samples: int = 25, sigma_position_m: float = 0.005, sigma_rotation_rad: float = 0.05,
                     sigma_mu: float = 0.1, seed: int = 0, shape: ObjectShape | None = None,
                     region: GraspRegion | None = None, push_out: bool = True) -> HoldProbability:
    """Hold probability of ``presentation`` (its ``position`` and ``rotation``), see the module docstring.

    ``shape`` / ``region``: ``object_shape(obj)`` and ``grasp_region(kin)`` when the caller has
    them (a plan computes them once: the hull widths of a finely tessellated capsule cost ~0.4 s).

    Raises:
        PlanningError: samples < 1 or a sigma that is negative or not finite.
    """
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise PlanningError(f"samples must be an integer >= 1, got {samples!r}")
    sp = _check_sigma("sigma_position_m", sigma_position_m)
    sr = _check_sigma("sigma_rotation_rad", sigma_rotation_rad)
    sm = _check_sigma("sigma_mu", sigma_mu)
    rng = np.random.default_rng(seed)
    shape = object_shape(obj) if shape is None else shape
    region = grasp_region(kin) if region is None else region
    hv = None if presentation.evaluation is None else presentation.evaluation.result.holding
    produced = settings.stability == "produced" and hv is not None and hv.pull_N is not None
    pull = hv.pull_N if produced else math.nan
    held, tensions = 0, []
    worst = None
    for _ in range(int(samples)):
        dp = rng.normal(0.0, sp, 3)
        w = rng.normal(0.0, sr, 3)
        dmu = rng.normal(0.0, sm)
        R = Rotation.from_rotvec(w).as_matrix() @ presentation.rotation
        c = presentation.position + dp
        if push_out:
            c = repair(c, R, shape, region)
        s = settings.with_(mu=min(MU_HIGH, max(0.0, settings.mu + dmu)))
        if produced:  # judged at the nominal's pull: one solve of the produced forces, not a pull scan
            cand = evaluate_presentation(kin, obj, c, R, s.with_(stability="weak"))
            ev = cand.evaluation
            ok = (ev is not None and cand.admissible and len(ev.result.contacts) >= MIN_GRASP_CONTACTS
                  and forces_at_pull(kin, ev.object, ev.angles, ev.result, s, pull).holds)
            t = pull if ok else math.nan
        else:
            cand = evaluate_presentation(kin, obj, c, R, s)
            ok, t = cand.holds, cand.tension_N
        tensions.append(t)
        if ok:
            held += 1
            worst = t if worst is None else max(worst, t)
    return HoldProbability(held / samples, int(samples), held, worst, tuple(tensions), wilson_interval(held, int(samples)))
