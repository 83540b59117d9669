"""The grasp planner: how to present an object so the hand holds it with the least pull.

``plan_grasps(kin, obj, settings, budget)`` searches the object's pose in the palm frame (6-D:
centre-of-mass position and orientation); for each pose tried the hand closes fully (each finger
stops at its first contact) and :func:`~handgrasp_ros.evaluation.evaluate_grasp` judges the
grasp under ``settings`` (gravity direction, friction, the wearer's cable limit). The object's
own pose is ignored. The search ranks by :func:`~handgrasp_ros.planning.candidate.rank_key`:
admissible (no overlap with the open hand) first, then holds (equilibrium with every cable
tension ``T_i >= 0``), then within the wearer's fatigue-free cable limit, then the least total
cable tension. The best ``top`` distinct candidates (at least ``min_distance_m`` apart in
:func:`pose_distance`, as GraspIt! keeps its best 20 apart) are kept; the first ``robust_top``
of them get a hold probability (:mod:`~handgrasp_ros.planning.robustness`) and are ranked for the
wearer (``rank="wearer"``, the default: :func:`rerank`):

1. admissible, and holds within the fatigue-free limit;
2. robust: hold probability at least ``probability_floor`` (0.9), the more probable first below it;
3. the pull a wearer needs to be safe: the worst pull among the perturbed presentations that
   hold within the limit (unbinned: no tension bin edge decides);
4. the nominal pull.

``rank="tension"`` keeps the search's order (least tension first, in bins of 1 % of the limit).
The hold probability reported for a kept candidate comes from fresh draws, independent of the
draws it was ranked on (:func:`~handgrasp_ros.planning.robustness.fresh_seed`), with its 95 %
interval: the ranking's own estimate picks the lucky winner and would be biased high.

Search (``strategy="ours"``), on ``budget`` evaluations:

1. geometric seeds: the object's principal axes put along the palm axes (the 24 proper
   axis-aligned orientations, the longest axis across the fingers first, as a cup is held),
   each placed against the palm (just under it) and in front of the thumb, at two depths
   (:func:`seed_presentations`);
2. cross-entropy refinement: each generation draws presentations from a Gaussian mixture
   centred on the elite (best distinct) candidates so far, weighted by rank, position sigma
   12 mm -> 1 mm and orientation sigma 0.35 -> 0.03 rad over the budget.

Every presentation is first pushed out of the palm and the thumb (:func:`geometry.repair`), the
way a palm pushes a presented object. Two baselines share the evaluation, the repair and the
budget (``strategy="random"``: uniform positions in the grasp region and uniform rotations;
``strategy="anneal"``: GraspIt!-style simulated annealing over the same 6-D pose, energy
:func:`~handgrasp_ros.planning.candidate.energy` of the ranking key) for ``bench/bench_planner.py``.

When nothing holds, :func:`explain` says why from the verdicts over the whole search.

With ``settings.stability == "produced"`` the search ranks on the weak verdict (a necessary
condition of the produced one with the same contacts, ~50x cheaper), and each weak hold is checked
by one solve of the forces the hand produces at :data:`PRODUCED_PROBE_FRACTION` of the wearer's
limit: one they do not hold there ranks as no hold (``Candidate.demoted``), above every weak
no-hold and ordered by how far the object settled there (``Candidate.probe_settle``), so the
search moves toward what the mechanism holds. The ``top`` kept candidates are then judged by the produced
verdict in full (:mod:`handgrasp_ros.holding`: the pull scan) and ranked again on it, its pull in
place of the least tension; when none of them holds, the next ``top`` distinct weak holds are
judged in full too (:data:`PRODUCED_SECOND_BATCH`: the one-pull probe misses holds that need
another pull; on 30 tuning polyhedra of seeds 9601-9630 it found 18 plans that hold against 16,
for ~0.9 s more CPU a plan).

Large meshes (more than :data:`~handgrasp_ros.objects.proxy.PROXY_ABOVE_TRIANGLES` collision
triangles) are searched on a coarser collision proxy (:func:`~handgrasp_ros.objects.proxy.collision_proxy`:
vertex clustering, at most :data:`~handgrasp_ros.objects.proxy.PROXY_TRIANGLES` triangles, the
same mass properties); every kept candidate is then evaluated again on the full mesh, and its
verdict, tension and hold probability are the full mesh's (``verdicts`` and
``first_hold_evaluation`` count the search, on the proxy).

A plan can be stopped (``stop``: polled before every evaluation and before every hold
probability; it returns why, e.g. ``cancelled``): the plan then ends with the best candidates
found so far, their hold probabilities where already computed, and says so (``stopped``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from handgrasp_ros.evaluation import analyse_contacts
from handgrasp_ros.exceptions import PlanningError
from handgrasp_ros.grasp.verdict import ReasonCode
from handgrasp_ros.holding import forces_at_pull
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.objects.proxy import collision_proxy
from handgrasp_ros.planning.candidate import HOLDS, INADMISSIBLE, OVER_LIMIT, Candidate, energy, evaluate_presentation
from handgrasp_ros.planning.geometry import GraspRegion, ObjectShape, grasp_region, object_shape, repair
from handgrasp_ros.planning.robustness import fresh_seed, hold_probability
from handgrasp_ros.settings import DEFAULTS, GraspSettings

#: Called before every evaluation of a plan: None (or "") to go on, else why the plan stops.
StopCheck = Callable[[], "str | None"]

#: With stability produced, the search checks each weak hold at this fraction of the wearer's
#: fatigue-free limit (10 N of 40 N by default: a comfortable pull; most produced holds hold there).
PRODUCED_PROBE_FRACTION: float = 0.25
#: With stability produced, when none of the kept candidates holds, this many times ``top`` more
#: distinct weak holds are judged in full.
PRODUCED_SECOND_BATCH: int = 1

STRATEGIES = ("ours", "random", "anneal")
RANKS = ("wearer", "tension", "robust", "epsilon")


@dataclass(frozen=True)
class PlanOptions:
    """How a plan searches and what it keeps.

    Attributes:
        top: candidates kept (K), distinct.
        min_distance_m: least :func:`pose_distance` between two kept candidates, m.
        robust_top: the first this many kept candidates get a hold probability (0: none).
        robust_samples: perturbed presentations per hold probability (N).
        sigma_position_m, sigma_rotation_rad, sigma_mu: the perturbations' standard deviations
            (position per axis, m; orientation, rad, about a random axis per component; friction).
        rank: ``wearer`` (the module ranking, default), ``tension`` (the search's order: least
            tension first), ``robust`` (hold probability first among the candidates that have
            one) or ``epsilon`` (epsilon before tension among holding ones).
        probability_floor: with ``wearer``, the hold probability a candidate needs to rank as
            robust, in [0, 1].
        push_out: perturbed presentations are pushed out of the palm and thumb before they are
            judged (False: the raw mode, judged where they fall).
        fresh_samples: perturbed presentations of the reported hold probability, drawn
            independently of the ``robust_samples`` that ranked the candidate.
        strategy: ``ours``, ``random`` or ``anneal``.
        seed: seed of every random draw (plans are reproducible).
        stop_after_hold: stop the search at the first holding, in-limit grasp (for benchmarks
            of evaluations to the first hold).
    """

    top: int = 20
    min_distance_m: float = 0.005
    robust_top: int = 8
    robust_samples: int = 25
    sigma_position_m: float = 0.005
    sigma_rotation_rad: float = 0.05
    sigma_mu: float = 0.1
    rank: str = "wearer"
    probability_floor: float = 0.9
    push_out: bool = True
    fresh_samples: int = 25
    strategy: str = "ours"
    seed: int = 0
    stop_after_hold: bool = False

    def check(self) -> None:
        """Raise :class:`PlanningError` naming the first bad field."""
        if not (isinstance(self.top, int) and self.top >= 1):
            raise PlanningError(f"top must be an integer >= 1, got {self.top!r}")
        if not (isinstance(self.robust_top, int) and self.robust_top >= 0):
            raise PlanningError(f"robust_top must be an integer >= 0, got {self.robust_top!r}")
        for name in ("robust_samples", "fresh_samples"):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise PlanningError(f"{name} must be an integer >= 1, got {v!r}")
        f = self.probability_floor
        if isinstance(f, bool) or not (isinstance(f, (int, float)) and 0.0 <= f <= 1.0):
            raise PlanningError(f"probability_floor must be a number in [0, 1], got {f!r}")
        for name in ("min_distance_m", "sigma_position_m", "sigma_rotation_rad", "sigma_mu"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise PlanningError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.rank not in RANKS:
            raise PlanningError(f"rank must be one of {', '.join(RANKS)}, got {self.rank!r}")
        if self.strategy not in STRATEGIES:
            raise PlanningError(f"strategy must be one of {', '.join(STRATEGIES)}, got {self.strategy!r}")


@dataclass
class GraspPlan:
    """The result of :func:`plan_grasps`.

    Attributes:
        object_name: the object planned.
        candidates: the best distinct candidates, ranked (best first).
        holds: True when the best candidate holds within the fatigue-free limit.
        reason: one line: the best grasp's tension and hold probability, or why nothing holds.
        reason_code: ``ok`` or the aggregated failure (``object_overlaps_hand``,
            ``wider_than_aperture``, ``tension_over_limit``, ``no_contact``, ``gravity_not_resistible``:
            :class:`~handgrasp_ros.grasp.verdict.ReasonCode` values; ``stopped``: stopped before the
            first evaluation).
        evaluations: grasp evaluations spent by the search (robustness samples not included).
        robust_evaluations: evaluations spent on hold probabilities.
        first_hold_evaluation: 1-based count of evaluations until the first holding, in-limit
            grasp (None: none found).
        verdicts: reason code -> how many admissible poses of the search ended so
            (``object_overlaps_hand`` counts the inadmissible ones).
        aperture_m: the hand's maximum opening; min_width_m: the object's smallest width.
        limit_N: the fatigue-free cable limit, N.
        time_s: wall time of the whole plan, s; cpu_s: its CPU time (this process), s.
        settings, options: what was planned with.
        stopped: why the plan ended before its budget (what ``stop`` returned), else None.
        proxy: the collision proxy searched on (:meth:`~handgrasp_ros.objects.proxy.Proxy.to_dict`),
            else None.
    """

    object_name: str
    candidates: list[Candidate]
    holds: bool
    reason: str
    reason_code: str
    evaluations: int
    robust_evaluations: int
    first_hold_evaluation: int | None
    verdicts: dict[str, int]
    aperture_m: float
    min_width_m: float
    limit_N: float
    time_s: float
    settings: GraspSettings
    options: PlanOptions
    best_over_limit_N: float | None = None
    cpu_s: float = 0.0
    stopped: str | None = None
    proxy: dict | None = None

    @property
    def best(self) -> Candidate | None:
        return self.candidates[0] if self.candidates else None

    def to_dict(self) -> dict:
        """JSON-ready (plain floats, lists, str, bool, None)."""
        return {
            "object": self.object_name, "holds": self.holds, "reason": self.reason, "reason_code": self.reason_code,
            "evaluations": self.evaluations, "robust_evaluations": self.robust_evaluations,
            "first_hold_evaluation": self.first_hold_evaluation, "verdicts": dict(self.verdicts),
            "aperture_m": self.aperture_m, "min_width_m": self.min_width_m, "limit_N": self.limit_N,
            "time_s": self.time_s, "cpu_s": self.cpu_s, "rank": self.options.rank, "strategy": self.options.strategy,
            "stopped": self.stopped, "proxy": self.proxy,
            "candidates": [c.to_dict() for c in self.candidates],
        }


def pose_distance(a: Candidate, b: Candidate, length_m: float) -> float:
    """``|c_a - c_b| + L angle(R_a^T R_b)``, m: centre-of-mass distance plus the rotation angle
    scaled by the object's characteristic length ``L`` (the arc a point on its bounding sphere
    travels)."""
    cos = (np.trace(a.rotation.T @ b.rotation) - 1.0) / 2.0
    return float(np.linalg.norm(a.position - b.position)) + length_m * math.acos(min(1.0, max(-1.0, cos)))


def proper_axis_rotations() -> list[np.ndarray]:
    """The 24 signed permutation matrices with determinant +1 (the cube's rotations)."""
    out = []
    for perm in ((0, 1, 2), (1, 0, 2), (2, 1, 0), (0, 2, 1), (1, 2, 0), (2, 0, 1)):
        for sx in (1, -1):
            for sy in (1, -1):
                for sz in (1, -1):
                    P = np.zeros((3, 3))
                    for row, (col, sg) in enumerate(zip(perm, (sx, sy, sz))):
                        P[row, col] = sg
                    if np.linalg.det(P) > 0:
                        out.append(P)
    return out


def seed_presentations(shape: ObjectShape, region: GraspRegion) -> list[tuple[np.ndarray, np.ndarray]]:
    """Geometric seeds ``(c, R)``: principal axes along the palm axes, against the palm and the thumb.

    Orientation order: the longest principal axis along palm y (across the fingers), then along
    x, then along z. Each orientation is placed at two depths: its hull 2 mm under the palm and
    2 mm in front of the thumb, then 8 mm / 10 mm further away; y centred between the fingers.
    """
    rots = proper_axis_rotations()
    # R = P E^T maps principal axis k to palm axis where P's column k points
    order = {1: 0, 0: 1, 2: 2}
    rots.sort(key=lambda P: order[int(np.argmax(np.abs(P[:, 0])))])
    y0 = 0.5 * (region.finger_y[0] + region.finger_y[1])
    out = []
    for dx, dz in ((0.002, 0.002), (0.010, 0.008)):
        for P in rots:
            R = P @ shape.axes.T
            v = shape.hull_vertices @ R.T
            lo, hi = v.min(axis=0), v.max(axis=0)
            c = np.array([region.x_thumb + dx - lo[0], y0 - 0.5 * (lo[1] + hi[1]), region.z_top - dz - hi[2]])
            out.append((c, R))
    return out


class _Search:
    """The evaluations of one plan: every candidate tried, counted against the budget."""

    def __init__(self, kin, obj: GraspObject, settings: GraspSettings, budget: int, options: PlanOptions,
                 progress: Callable[[int, int], None] | None, stop: StopCheck | None = None,
                 shape: ObjectShape | None = None, probe: tuple[GraspSettings, float] | None = None) -> None:
        # epsilon only breaks ties among the kept candidates: computed for them at the end
        self.kin, self.obj, self.budget, self.options = kin, obj, budget, options
        self.settings = settings.with_(compute_epsilon=False, compute_volume=False)
        self.shape = object_shape(obj) if shape is None else shape
        self.stop, self.stopped = stop, None
        self.region = grasp_region(kin)
        self.tried: list[Candidate] = []
        self.first_hold: int | None = None
        self.progress = progress
        self.rng = np.random.default_rng(options.seed)
        #: with stability produced: (settings, pull N) at which each weak hold is checked
        self.probe: tuple[GraspSettings, float] | None = probe

    @property
    def left(self) -> int:
        return self.budget - len(self.tried)

    @property
    def done(self) -> bool:
        if self.left <= 0 or (self.options.stop_after_hold and self.first_hold is not None):
            return True
        return self.should_stop()

    def should_stop(self) -> bool:
        """True once ``stop`` has asked the plan to end (its reason kept in :attr:`stopped`)."""
        if self.stopped is None and self.stop is not None:
            self.stopped = self.stop() or None
        return self.stopped is not None

    def evaluate(self, c: np.ndarray, R: np.ndarray) -> Candidate:
        c = repair(c, R, self.shape, self.region)
        cand = evaluate_presentation(self.kin, self.obj, c, R, self.settings)
        ev = cand.evaluation
        if self.probe is not None and ev is not None and cand.tier >= OVER_LIMIT:
            # a weak hold the forces the hand produces do not hold at the probe pull ranks as no hold
            settings, pull = self.probe
            f = forces_at_pull(self.kin, ev.object, ev.angles, ev.result, settings, pull)
            cand.demoted, cand.probe_settle = not f.holds, f.settle_ratio
        cand.index = len(self.tried)
        self.tried.append(cand)
        if self.first_hold is None and cand.tier == HOLDS:
            self.first_hold = len(self.tried)
        if self.progress is not None and len(self.tried) % 10 == 0:
            self.progress(len(self.tried), self.budget + self.options.robust_top * self.options.robust_samples)
        return cand

    def elites(self, n: int, min_distance: float) -> list[Candidate]:
        return distinct_best(self.tried, n, min_distance, self.obj.characteristic_length)

    # ------------------------------------------------------------------ strategies
    def run_ours(self) -> None:
        for c, R in seed_presentations(self.shape, self.region)[: max(1, int(0.2 * self.budget))]:
            if self.done:
                return
            self.evaluate(c, R)
        start = len(self.tried)
        span = max(1, self.budget - start)
        gen = 16
        while not self.done:
            f = (len(self.tried) - start) / span
            sp = 0.012 * (1.0 / 12.0) ** f
            sr = 0.35 * (0.03 / 0.35) ** f
            elites = [e for e in self.elites(6, 0.5 * sp + 0.002) if e.tier > INADMISSIBLE] or self.tried[:1]
            w = np.log(len(elites) + 1.0) - np.log(np.arange(1, len(elites) + 1))
            w /= w.sum()
            for _ in range(min(gen, self.left)):
                if self.done:
                    return
                e = elites[int(self.rng.choice(len(elites), p=w))]
                c = e.position + self.rng.normal(0.0, sp, 3)
                R = Rotation.from_rotvec(self.rng.normal(0.0, sr, 3)).as_matrix() @ e.rotation
                self.evaluate(c, R)

    def random_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (m) of the centre of mass for the baselines: in front of the thumb and under
        the palm, grown by the object's size."""
        g, L = self.region, self.obj.characteristic_length
        lo = np.array([g.x_thumb, g.finger_y[0] - 0.5 * L, g.thumb_z_bottom - L])
        hi = np.array([g.finger_x_tip, g.finger_y[1] + 0.5 * L, g.z_top])
        return lo, hi

    def random_presentation(self) -> tuple[np.ndarray, np.ndarray]:
        """Uniform centre of mass in :meth:`random_box`, uniform rotation."""
        lo, hi = self.random_box()
        c = lo + self.rng.random(3) * (hi - lo)
        return c, Rotation.random(random_state=self.rng).as_matrix()

    def run_random(self) -> None:
        while not self.done:
            self.evaluate(*self.random_presentation())

    def _anneal_energy(self, cand: Candidate) -> float:
        """:func:`energy`, plus, for a pose no finger touches, the centre of mass' distance to
        the middle of the grasp region over the object's size (GraspIt!'s contact-distance term
        in spirit: a slope toward the hand)."""
        e = energy(cand.key)
        if cand.admissible and cand.key[1] == 0.0:
            lo, hi = self.random_box()
            e += float(np.linalg.norm(cand.position - 0.5 * (lo + hi))) / self.obj.characteristic_length
        return e

    def run_anneal(self) -> None:
        """GraspIt!-style simulated annealing on the same 6-D pose: a geometric temperature
        schedule 300 -> 0.3 over the budget, Gaussian neighbours shrinking with it (15 mm and
        0.5 rad at the start), the centre kept in :meth:`random_box`, Metropolis acceptance on
        :meth:`_anneal_energy`."""
        lo, hi = self.random_box()
        cur = self.evaluate(*self.random_presentation())
        e_cur = self._anneal_energy(cur)
        t0, t1 = 300.0, 0.3
        while not self.done:
            f = len(self.tried) / self.budget
            T = t0 * (t1 / t0) ** f
            scale = 0.2 + 0.8 * (1.0 - f)
            c = np.clip(cur.position + self.rng.normal(0.0, 0.015 * scale, 3), lo, hi)
            R = Rotation.from_rotvec(self.rng.normal(0.0, 0.5 * scale, 3)).as_matrix() @ cur.rotation
            new = self.evaluate(c, R)
            e_new = self._anneal_energy(new)
            if e_new <= e_cur or self.rng.random() < math.exp(-(e_new - e_cur) / T):
                cur, e_cur = new, e_new


def distinct_best(cands: list[Candidate], n: int, min_distance: float, length_m: float,
                  key: Callable[[Candidate], tuple] | None = None) -> list[Candidate]:
    """The best ``n`` candidates by ``key`` (default :attr:`Candidate.key`), each at least
    ``min_distance`` (m, :func:`pose_distance`) from every better one kept."""
    key = key or (lambda c: c.key)
    out: list[Candidate] = []
    for cand in sorted(cands, key=key, reverse=True):
        if all(pose_distance(cand, o, length_m) >= min_distance for o in out):
            out.append(cand)
            if len(out) >= n:
                break
    return out


def _verdict_counts(tried: list[Candidate]) -> Counter:
    counts: Counter = Counter()
    for c in tried:
        if not c.admissible:
            counts[ReasonCode.OBJECT_OVERLAPS_HAND.value] += 1
        elif c.evaluation is not None:
            counts[c.evaluation.result.reason_code.value] += 1
    return counts


def explain(plan_cands: list[Candidate], tried: list[Candidate], aperture_m: float, min_width_m: float,
            limit_N: float) -> tuple[bool, str, str, float | None]:
    """``(holds, reason_code, reason, best_over_limit_N)`` of a search (see :class:`GraspPlan`).

    With stability produced (the kept candidates judged by the forces the hand produces) and weak
    holds among the poses tried, nothing holding means the mechanism holds none of them: the
    reason says so, with the verdict of the best kept candidate."""
    best = plan_cands[0] if plan_cands else None
    if best is not None and best.holds:
        hp = "" if best.hold_probability is None else f", hold probability {best.hold_probability:.2f}"
        if best.hold_probability_ci95 is not None:
            lo, hi = best.hold_probability_ci95
            hp += f" (95 % interval {lo:.2f}-{hi:.2f})"
        return (True, ReasonCode.OK.value, f"holds with {best.tension_N:.2f} N of cable tension "
                f"({100 * best.tension_ratio:.0f}% of the fatigue-free limit {limit_N:.1f} N){hp}", None)
    n = len(tried)
    counts = _verdict_counts(tried)
    kept = [c for c in plan_cands if c.evaluation is not None and c.evaluation.result.stability == "produced"]
    # with produced the kept candidates' pulls are the mechanism's (the search's are the weak verdict's)
    over = [c.tension_N for c in (kept or tried) if c.tier == OVER_LIMIT]
    if best is None or not best.admissible:
        return (False, ReasonCode.OBJECT_OVERLAPS_HAND.value, f"the object overlaps the open hand in every one of the {n} poses "
                f"tried: it cannot be presented to this hand (make it smaller or scale the hand up)", None)
    weak_holds = counts[ReasonCode.OK.value] + counts[ReasonCode.TENSION_OVER_LIMIT.value]
    if kept and weak_holds and not any(c.tier == OVER_LIMIT for c in kept):
        b = kept[0].evaluation.result
        return (False, b.reason_code.value, f"the forces the hand produces hold none of the poses tried: some cone forces "
                f"balance the load in {weak_holds} of {n} (the weak verdict), but the mechanism's own do not; the best "
                f"kept ({len(kept)} judged in full): {b.reason}", None)
    if min_width_m > aperture_m:
        return (False, ReasonCode.WIDER_THAN_APERTURE.value, f"object wider than the hand's aperture: its smallest width "
                f"{min_width_m:.3f} m exceeds the maximum opening {aperture_m:.3f} m (thumb tip to fingertip, "
                f"open hand); use a smaller object or scale the hand up", None)
    if over:
        b = min(over)
        where = (f"{len(over)} of the {len(kept)} judged in full held over the limit" if kept else
                 f"{counts[ReasonCode.TENSION_OVER_LIMIT.value]} of {n} poses held over the limit")
        return (False, ReasonCode.TENSION_OVER_LIMIT.value, f"every holding candidate needs more than the fatigue-free limit: best "
                f"{b:.1f} N of {limit_N:.1f} N ({where}); lighten the object, raise the limit or add friction", b)
    touching = n - counts[ReasonCode.OBJECT_OVERLAPS_HAND.value] - counts[ReasonCode.NO_CONTACT.value]
    if touching <= 0:
        return (False, ReasonCode.NO_CONTACT.value, f"no finger reaches the object in any of the {n} poses tried "
                f"(smallest width {min_width_m:.3f} m): it is too small or too thin for this hand", None)
    return (False, ReasonCode.GRAVITY_NOT_RESISTIBLE.value, f"fingers touch but gravity is not resistible in any pose tried "
            f"({touching} of {n} poses touched; " + ", ".join(f"{k} {v}" for k, v in counts.most_common())
            + "); add friction, turn the hand or change the object", None)


def plan_grasps(kin, obj: GraspObject, settings: GraspSettings = DEFAULTS, budget: int = 500,
                options: PlanOptions = PlanOptions(),
                progress: Callable[[int, int], None] | None = None, stop: StopCheck | None = None) -> GraspPlan:
    """Plan how to present ``obj`` to the hand ``kin`` (see the module docstring).

    Args:
        kin: the hand (:class:`~handgrasp_ros.kinematics.model.HandKinematics`).
        obj: the object; its pose is ignored (the pose is what is planned).
        settings: how a grasp is closed and judged (gravity direction in the palm frame, mu,
            the wearer's limit); ``settings.fold`` is the commanded fold (1: close fully).
        budget: grasp evaluations the search may spend (>= 1); the hold probabilities add
            ``robust_top x robust_samples`` more.
        options: :class:`PlanOptions`.
        progress: called with ``(evaluations done, total)`` every 10 evaluations.
        stop: polled before every evaluation and hold probability; a non-empty string ends the
            plan with the best so far (:attr:`GraspPlan.stopped` says why). Thread-safe use:
            a ``threading.Event`` read in it.

    Returns:
        a :class:`GraspPlan` (``holds`` False with a reason when nothing holds).

    Raises:
        PlanningError: a bad budget or option.
    """
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise PlanningError(f"budget must be an integer >= 1 evaluation, got {budget!r}")
    options.check()
    t0, c0 = time.perf_counter(), time.process_time()
    proxy = collision_proxy(obj)
    # the search ranks on the weak verdict (a necessary condition of the produced one with the same
    # contacts, and ~50x cheaper), a weak hold checked by one solve of the produced forces at the
    # probe pull; with produced, the kept candidates are judged by it in full below
    produced = settings.stability == "produced"
    probe = (settings, PRODUCED_PROBE_FRACTION * settings.limit_N) if produced else None
    search = _Search(kin, obj if proxy is None else proxy.obj, settings.with_(stability="weak"), int(budget), options,
                     progress, stop, object_shape(obj), probe)  # the full object's hull: the repair keeps the full mesh out of the palm
    getattr(search, f"run_{options.strategy}")()
    L = obj.characteristic_length
    reanalyse = produced or settings.compute_epsilon is not False or settings.compute_volume

    def judged(picked: list[Candidate]) -> list[Candidate]:
        """``picked`` as reported: confirmed on the full mesh where the search ran on its proxy
        (every number reported is the full mesh's), then analysed again with the caller's epsilon
        / volume / stability settings (until the plan is stopped)."""
        if proxy is not None:
            confirmed = []
            for cand in picked:
                full = evaluate_presentation(kin, obj, cand.position, cand.rotation, search.settings)
                full.index = cand.index
                confirmed.append(full)
            picked = sorted(confirmed, key=lambda c: c.key, reverse=True)
        for cand in picked:
            ev = cand.evaluation
            if ev is not None and reanalyse:
                if search.should_stop():
                    break
                result = analyse_contacts(kin, ev.object, ev.contacts, ev.angles, settings)
                cand.evaluation = dataclasses.replace(ev, settings=settings, result=result)
                cand.demoted = False  # judged in full now
        return picked

    cands = judged(distinct_best(search.tried, options.top, options.min_distance_m, L))
    if produced and not any(c.holds for c in cands) and not search.should_stop():
        # none of the kept holds by the mechanism's forces: judge the next best distinct weak
        # holds in full too (the probe's one pull misses holds that need another)
        seen = {c.index for c in cands}
        more = [c for c in distinct_best(search.tried, PRODUCED_SECOND_BATCH * options.top + len(cands),
                                         options.min_distance_m, L)
                if c.index not in seen and c.evaluation is not None and c.evaluation.result.holds]
        second = [c for c in judged(more[: PRODUCED_SECOND_BATCH * options.top])
                  if c.evaluation is not None and c.evaluation.result.stability == "produced"]  # not cut by a stop
        cands = distinct_best(cands + second, options.top, options.min_distance_m, L)
    if produced:  # ranked again on the verdict of the forces the hand produces
        cands = sorted(cands, key=lambda c: c.key, reverse=True)
    robust_evals = 0
    total = len(search.tried) + options.robust_top * (options.robust_samples + options.fresh_samples)

    def probability(cand: Candidate, samples: int, seed: int):
        return hold_probability(kin, obj, cand, settings, samples, options.sigma_position_m, options.sigma_rotation_rad,
                                options.sigma_mu, seed=seed, shape=search.shape, region=search.region,
                                push_out=options.push_out)

    scored = cands[: options.robust_top]
    for i, cand in enumerate(scored):  # the draws the ranking uses
        if search.should_stop():
            break
        if cand.holds:
            r = probability(cand, options.robust_samples, options.seed + i)
            cand.selection_probability, cand.selection_worst_tension_N = r.probability, r.worst_tension_N
            robust_evals += options.robust_samples
        else:
            cand.selection_probability = 0.0
        if progress is not None:
            progress(len(search.tried) + robust_evals, total)
    cands = rerank(cands, options.rank, options.probability_floor)
    for i, cand in enumerate(scored):  # the reported ones: fresh draws, independent of the ranking's
        if search.should_stop() or cand.selection_probability is None:
            continue
        if cand.holds:
            r = probability(cand, options.fresh_samples, fresh_seed(options.seed + i))
            cand.hold_probability, cand.worst_tension_N = r.probability, r.worst_tension_N
            cand.hold_probability_ci95 = r.interval_95
            robust_evals += options.fresh_samples
        else:
            cand.hold_probability, cand.hold_probability_ci95 = 0.0, None
        if progress is not None:
            progress(len(search.tried) + robust_evals, total)
    limit = settings.fatigue_free_fraction * settings.wearer_max_cable_force_N
    holds, code, reason, over = explain(cands, search.tried, search.region.aperture_m, search.shape.min_width, limit)
    if search.stopped is not None:
        if not search.tried:
            code, reason = "stopped", f"stopped ({search.stopped}) before the first evaluation"
        else:
            reason += (f"; stopped ({search.stopped}) after {len(search.tried)} of {budget} evaluations: "
                       "the best found so far")
    return GraspPlan(
        object_name=obj.name, candidates=cands, holds=holds, reason=reason, reason_code=code,
        evaluations=len(search.tried), robust_evaluations=robust_evals, first_hold_evaluation=search.first_hold,
        verdicts=dict(_verdict_counts(search.tried)), aperture_m=search.region.aperture_m,
        min_width_m=search.shape.min_width, limit_N=limit, time_s=time.perf_counter() - t0,
        settings=settings, options=options, best_over_limit_N=over, cpu_s=time.process_time() - c0,
        stopped=search.stopped, proxy=None if proxy is None else proxy.to_dict(),
    )


def wearer_key(c: Candidate, floor: float) -> tuple:
    """The ``wearer`` rank of a candidate (module doc; larger is better): holds within the limit,
    hold probability at least ``floor`` (below it: the more probable first), the least pull a
    wearer needs to be safe, the least nominal pull, then the search's key."""
    p = -1.0 if c.selection_probability is None else c.selection_probability
    safe = c.selection_worst_tension_N if c.selection_worst_tension_N is not None else c.tension_N
    holds = c.holds
    return (holds, holds and p >= floor, p if holds and p < floor else 0.0,
            -safe if holds and math.isfinite(safe) else -math.inf, -c.tension_N if holds else 0.0, c.key)


def rerank(cands: list[Candidate], rank: str, floor: float = 0.9) -> list[Candidate]:
    """Order kept candidates by ``rank``: ``wearer`` (:func:`wearer_key`, with probability floor
    ``floor``), ``tension`` (:attr:`Candidate.key`), ``robust`` (those
    with a hold probability first, by it, then the key) or ``epsilon`` (holding ones by epsilon,
    then tension)."""
    if rank == "wearer":
        return sorted(cands, key=lambda c: wearer_key(c, floor), reverse=True)
    if rank == "robust":
        return sorted(cands, key=lambda c: (c.tier >= HOLDS, -1.0 if c.selection_probability is None
                                            else c.selection_probability, c.key), reverse=True)
    if rank == "epsilon":
        return sorted(cands, key=lambda c: (c.tier, c.key[3] if c.tier >= OVER_LIMIT else 0.0, c.key), reverse=True)
    return sorted(cands, key=lambda c: c.key, reverse=True)


__all__ = ["GraspPlan", "PlanOptions", "StopCheck", "plan_grasps", "pose_distance", "seed_presentations", "distinct_best",
           "explain", "rerank", "wearer_key", "STRATEGIES", "RANKS"]
