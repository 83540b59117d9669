"""A hand design study: hand variants x objects -> planned grasps -> a Parquet dataset.

No rclpy. For every (variant, object) pair :func:`~handgrasp_ros.planning.plan_grasps` searches
how to present the object to the variant's hand (settings of the study, friction of the variant)
and the top K distinct candidates become rows (:mod:`handgrasp_ros.study.columns`). One pair is
one task (a plan: hundreds of grasp evaluations, ~0.1-1 s, well above the ~10 ms under which
a distributed task gains nothing); each task's rows are written as their own Parquet file
``chunks/task-NNNNN.parquet`` as soon as the task is done (written to a temporary name, then
renamed), so a crash or Ctrl-C loses only the tasks in flight and ``resume=True`` skips the
written ones. When every task is written, ``grasps.parquet`` (all rows, task order), the card
``dataset.json``, ``summary.csv`` and ``study.png`` are made from the chunk files.

Determinism: a pair's plan is seeded by :func:`pair_seed` (a hash of the study seed, the
variant name and the object string): the same inputs and seeds give the same rows whatever
the engine, the number of workers or the order in which the tasks finish.

Engines: ``local`` (``multiprocessing`` over ``processes`` cores; 1: in this process) and
``ray`` (an existing cluster at ``address``, or a local one of ``processes`` CPUs started for
the run and stopped after it; Ray is an optional dependency, ``requirements-ray.txt``). Before the
first task the engine warms up (:func:`warm_up`: the solvers' libraries, every variant's hand
and contact solver): the local engine in this process, whose forked workers inherit it; on Ray,
each of the :class:`StudyWorker` actors (one per CPU) when it starts.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from handgrasp_ros.exceptions import HandgraspError, StudyError
from handgrasp_ros.grasp import verdict
from handgrasp_ros.grasp.result_row import finite_or_none, result_fields
from handgrasp_ros.grasp.verdict import ReasonCode
from handgrasp_ros.hand.variants import HandVariant
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.planning.planner import PlanOptions
from handgrasp_ros.settings import GraspSettings
from handgrasp_ros.study.columns import COLUMN_NAMES, FINGERS
from handgrasp_ros.study.files import CHUNK_DIR, MANIFEST, write_chunk
from handgrasp_ros.workers import process_context

ENGINES = ("local", "ray")
#: ray.init of a local Ray waits 30 s (fixed in Ray) for its raylet to register; on an overloaded
#: machine that can pass, so a local start is tried this many times.
RAY_START_ATTEMPTS = 3


@dataclass(frozen=True)
class StudyTask:
    """One chunk of work: plan one object on one hand variant.

    Attributes:
        index: the pair's index (variant-major, then object order).
        variant: the hand variant.
        object_spec: the object as given (``handgrasp evaluate``'s object string).
        spec: the parsed object spec (:func:`handgrasp_ros.objects.load_object`).
        seed: the plan's seed (:func:`pair_seed`).
        settings: grasp settings, the variant's friction applied.
        budget: grasp evaluations of the search.
        options: the plan's options (its seed is ``seed``).
        base_dir: folder relative object paths are resolved against.
    """

    index: int
    variant: HandVariant
    object_spec: str
    spec: Mapping[str, Any]
    seed: int
    settings: GraspSettings
    budget: int
    options: PlanOptions
    base_dir: str | None = None


@dataclass
class StudyResult:
    """What :func:`run_study` did.

    Attributes:
        out_dir: the study folder.
        tasks: pairs in the study; run: pairs run now; skipped: pairs already written (resume).
        rows: rows in ``grasps.parquet``.
        evaluations: grasp evaluations of the pairs run now (search + hold probabilities).
        wall_s: wall time of the tasks run now, s (the engine's start-up and stop excluded).
        engine_start_s: time to start (or connect to) the engine and warm it up (:func:`warm_up`), s.
        engine_stop_s: time to stop the engine after the last result, s (a local Ray's
            ``ray.shutdown()`` takes ~1.4 s on 2 cores; the pool's terminate, milliseconds).
        paths: name -> path of every file written.
        summary: the per-variant summary (:func:`handgrasp_ros.study.report.summarise`).
    """

    out_dir: Path
    tasks: int
    run: int
    skipped: int
    rows: int
    evaluations: int
    wall_s: float
    engine_start_s: float
    engine_stop_s: float = 0.0
    paths: dict[str, Path] = field(default_factory=dict)
    summary: list[dict[str, Any]] = field(default_factory=list)

    @property
    def grasps_per_s(self) -> float:
        """Grasp evaluations per second of wall time (the pairs run now)."""
        return self.evaluations / self.wall_s if self.wall_s > 0 else math.nan


def pair_seed(study_seed: int, variant: str, object_spec: str) -> int:
    """Seed of one pair's plan: the first 31 bits of SHA-256 of ``"seed|variant|object"``.

    Depends only on these three, not on the engine, the worker or the chunk order."""
    digest = hashlib.sha256(f"{int(study_seed)}|{variant}|{object_spec}".encode()).digest()
    return int.from_bytes(digest[:4], "big") & 0x7FFFFFFF


def make_tasks(variants: Sequence[HandVariant], objects: Sequence[str], settings: GraspSettings, budget: int,
               options: PlanOptions, seed: int = 0, ycb_root: str | Path | None = None,
               base_dir: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> list[StudyTask]:
    """Every (variant, object) pair as a :class:`StudyTask`, variant-major.

    ``overrides``: spec fields set on every object (``mass``, ``density``, ``mesh_scale``).

    Raises :class:`StudyError` (an object string that does not parse, a duplicate variant or
    object, no variant or object, a bad budget) and ``PlanningError`` (bad options).
    """
    from handgrasp_ros.objects.spec import parse_object_string

    if not variants:
        raise StudyError("the study has no hand variant")
    if not objects:
        raise StudyError("the study has no object")
    names = [v.name for v in variants]
    for seq, what in ((names, "variant"), (list(objects), "object")):
        dup = sorted({x for x in seq if seq.count(x) > 1})
        if dup:
            raise StudyError(f"{what} {dup[0]!r} is given twice")
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise StudyError(f"budget must be an integer >= 1 evaluation, got {budget!r}")
    options.check()
    specs = []
    for text in objects:
        try:
            spec = parse_object_string(text, ycb_root=ycb_root)
            spec.update(overrides or {})
            specs.append(spec)
        except HandgraspError as e:
            raise StudyError(f"object {text!r}: {e}") from None
    tasks = []
    for v in variants:
        s = settings if v.mu is None else settings.with_(mu=v.mu)
        for text, spec in zip(objects, specs):
            ps = pair_seed(seed, v.name, text)
            tasks.append(StudyTask(index=len(tasks), variant=v, object_spec=text, spec=spec, seed=ps, settings=s,
                                   budget=int(budget), options=_with_seed(options, ps),
                                   base_dir=None if base_dir is None else str(base_dir)))
    return tasks


def _with_seed(options: PlanOptions, seed: int) -> PlanOptions:
    from dataclasses import replace

    return replace(options, seed=seed)


# ----------------------------------------------------------------------------- one task
_KIN_CACHE: dict[str, Any] = {}
_OBJ_CACHE: dict[str, Any] = {}


def _kinematics(variant: HandVariant):
    """The variant's hand model, built once per worker process."""
    key = f"{variant.name}|{variant.config!r}"
    kin = _KIN_CACHE.get(key)
    if kin is None:
        if len(_KIN_CACHE) > 16:
            _KIN_CACHE.clear()
        kin = _KIN_CACHE[key] = HandKinematics(variant.config)
    return kin


def _object(task: StudyTask):
    from handgrasp_ros.objects.spec import load_object

    key = json.dumps(task.spec, sort_keys=True, default=str) + f"|{task.base_dir}"
    obj = _OBJ_CACHE.get(key)
    if obj is None:
        if len(_OBJ_CACHE) > 64:
            _OBJ_CACHE.clear()
        obj = _OBJ_CACHE[key] = load_object(task.spec, base_dir=None if task.base_dir is None else Path(task.base_dir))
    return obj


def warm_up(variants: Sequence[HandVariant]) -> None:
    """Load in this process what a task would otherwise load on first use: the planner, the
    libraries its solvers import when first needed (Pinocchio, coal, Clarabel) and, per variant,
    the hand model with its Pinocchio model and first-contact solver (collision shapes, compiled
    kernel). The engines call it before the first task: the local pool's workers, forked after
    it, inherit all of it, and a Ray actor runs it when it starts. Without it every worker paid
    ~0.1-0.15 s of imports and builds inside its first task, once per worker instead of once."""
    import clarabel  # noqa: F401 - grasp.conic's solver, imported there on first use

    import handgrasp_ros.planning  # noqa: F401
    from handgrasp_ros.contacts import solver_for

    for v in variants:
        kin = _kinematics(v)
        kin.model  # noqa: B018 - builds the Pinocchio model (HandKinematics loads it on first use)
        solver_for(kin)


def run_task(task: StudyTask) -> tuple[int, list[dict[str, Any]], int]:
    """Plan one pair; ``(task index, rows, evaluations)``. Runs in a worker (local or Ray).

    Raises :class:`StudyError` when the object cannot be loaded (a bad file or field)."""
    from handgrasp_ros.planning import plan_grasps

    kin = _kinematics(task.variant)
    try:
        obj = _object(task)
    except HandgraspError as e:
        raise StudyError(f"object {task.object_spec!r}: {e}") from None
    plan = plan_grasps(kin, obj, task.settings, task.budget, task.options)
    rows = [candidate_row(task, plan, rank, cand, kin) for rank, cand in enumerate(plan.candidates)]
    return task.index, rows, plan.evaluations + plan.robust_evaluations


_THREADS_LIMITED = False


def worker_task(task: StudyTask) -> tuple[int, list[dict[str, Any]], int]:
    """:func:`run_task` in a worker process of an engine: first limits the process' BLAS and
    OpenMP pools to one thread (once per process). A worker is one task on one core; numpy's and
    scipy's OpenBLAS and the OpenMP runtime would otherwise start a thread per core in every
    worker and oversubscribe the cores (Ray sets ``OMP_NUM_THREADS=1`` in its workers for the
    same reason; a fork of a process that imported numpy can only be limited at run time)."""
    global _THREADS_LIMITED
    if not _THREADS_LIMITED:
        try:
            from threadpoolctl import threadpool_limits

            threadpool_limits(limits=1)
        except ImportError:  # an optional speed-up: the rows are the same without it
            pass
        _THREADS_LIMITED = True
    return run_task(task)


#: Dataset columns read from :func:`~handgrasp_ros.grasp.result_row.result_fields` under the
#: same name (the per-finger loads are read apart: every finger has its column).
_RESULT_COLUMNS: frozenset[str] = frozenset((
    "level", "holds", "reason_code", "reason", "cone_decided", "solver", "pyramid_reason_code", "equilibrium",
    "force_closure", "force_closure_margin", "epsilon", "contacts", "cable_tension_N", "required_cable_tension_N",
    "cable_tension_ratio",
))


def candidate_row(task: StudyTask, plan, rank: int, cand, kin) -> dict[str, Any]:
    """One dataset row (:data:`~handgrasp_ros.study.columns.COLUMNS`) of a kept candidate."""
    from handgrasp_ros.spatial import rpy_from_matrix

    v = task.variant
    ev = cand.evaluation
    r = None if ev is None else ev.result
    rpy = rpy_from_matrix(cand.pose[:3, :3])
    row: dict[str, Any] = {
        "task": task.index, "variant": v.name, "scale": v.scale, "mu": float(task.settings.mu),
        "full_fold_excursion_m": v.full_fold_excursion_m, "wrist_lever_arm_m": v.wrist_lever_arm_m,
        "object_spec": task.object_spec, "object": plan.object_name, "kind": "", "mass_kg": None,
        "pair_seed": task.seed, "rank": rank, "evaluation_index": int(cand.index),
        "plan_holds": bool(plan.holds), "plan_reason_code": plan.reason_code,
        "plan_evaluations": int(plan.evaluations), "plan_robust_evaluations": int(plan.robust_evaluations),
        "x_m": float(cand.pose[0, 3]), "y_m": float(cand.pose[1, 3]), "z_m": float(cand.pose[2, 3]),
        "roll_rad": float(rpy[0]), "pitch_rad": float(rpy[1]), "yaw_rad": float(rpy[2]),
        "com_x_m": float(cand.position[0]), "com_y_m": float(cand.position[1]), "com_z_m": float(cand.position[2]),
        "admissible": bool(cand.admissible), "holds_in_limit": bool(cand.holds),
        "limit_N": float(task.settings.fatigue_free_fraction * task.settings.wearer_max_cable_force_N),
        "hold_probability": finite_or_none(cand.hold_probability), "worst_tension_N": finite_or_none(cand.worst_tension_N),
    }
    row.update({c: None for c in COLUMN_NAMES if c not in row})
    if ev is None or r is None:
        row.update({"level": verdict.ERROR, "holds": False, "reason_code": ReasonCode.EVALUATION_FAILED.value,
                    "reason": verdict.EVALUATION_FAILED_REASON,
                    "contacts": 0, "equilibrium": False, "force_closure": False, "wrist_angle_in_range": False,
                    "contact_finger": [], "contact_link": [], "contact_point_m": [], "contact_normal": []})
        return row
    fields = result_fields(r)  # the verdict's fields; NaN (not computed, cannot hold) as null
    row.update({"kind": ev.object.kind, "mass_kg": float(ev.object.mass)})
    row.update({k: finite_or_none(v) if isinstance(v, float) else v for k, v in fields.items() if k in _RESULT_COLUMNS})
    for f in FINGERS:
        row[f"normal_force_{f}_N"] = finite_or_none(fields.get(f"normal_force_{f}_N"))
        row[f"cable_tension_{f}_N"] = finite_or_none(fields.get(f"cable_tension_{f}_N"))
        fr = ev.closure.results.get(f)
        row[f"s_contact_{f}"] = None if fr is None or fr.s_contact is None else float(fr.s_contact)
    touching = {c.finger for c in r.contacts}
    if r.contacts:
        folds = ev.closing_folds  # a tendon finger's last link touches later than its first
        s_star = max((float(folds[f]) for f in touching if f in folds), default=0.0)
        wrist = kin.cable.wrist_angle_for_fold(s_star)
        lo, hi = v.config.wrist_angle_range
        row.update({"fold_at_contact": s_star, "wrist_angle_rad": wrist, "wrist_angle_in_range": bool(lo <= wrist <= hi)})
    else:
        row["wrist_angle_in_range"] = False
    row["contact_finger"] = [c.finger for c in r.contacts]
    row["contact_link"] = [c.link for c in r.contacts]
    row["contact_point_m"] = [[float(x) for x in c.point] for c in r.contacts]
    row["contact_normal"] = [[float(x) for x in c.normal] for c in r.contacts]
    forces = [[float(x) for x in cf.force_N] for cf in r.forces]
    if len(forces) == len(r.contacts) and forces and all(math.isfinite(x) for f in forces for x in f):
        row["contact_force_N"] = forces  # else null: the min-norm problem has no solution
    return row


# ----------------------------------------------------------------------------- files
def manifest(tasks: Sequence[StudyTask], seed: int) -> dict[str, Any]:
    """What defines the study's rows (its resume key): variants, objects, settings, options, seed."""
    t0 = tasks[0]
    opts = asdict(t0.options)
    opts.pop("seed")
    variants = {}
    for t in tasks:
        v = t.variant
        variants.setdefault(v.name, {"changes": {k: _jsonable(x) for k, x in v.changes.items()},
                                     "hand_config_sha256": hashlib.sha256(repr(v.config).encode()).hexdigest()})
    settings = {k: _jsonable(x) for k, x in asdict(t0.settings).items() if k != "mu"}
    return {"seed": int(seed), "budget": t0.budget, "options": opts, "settings": settings,
            "variants": variants, "objects": {t.object_spec: _jsonable(t.spec) for t in tasks},
            "tasks": len(tasks)}


def _jsonable(x: Any) -> Any:
    if isinstance(x, (tuple, list)):
        return [_jsonable(v) for v in x]
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, Path):
        return str(x)
    return x


def read_rows(path: str | Path):
    """A study's rows (``grasps.parquet`` or a chunk file) as a pyarrow Table."""
    import pyarrow.parquet as pq

    return pq.read_table(path)


def _prepare_out_dir(out_dir: Path, man: dict[str, Any], resume: bool) -> set[int]:
    """Create the study folder or check it for a resume; the task indices already written."""
    (out_dir / CHUNK_DIR).mkdir(parents=True, exist_ok=True)
    mpath = out_dir / MANIFEST
    written = {int(p.stem.split("-")[1]) for p in (out_dir / CHUNK_DIR).glob("task-*.parquet")}
    for p in (out_dir / CHUNK_DIR).glob("task-*.parquet.tmp*"):  # a task in flight when a run died
        p.unlink()
    if mpath.is_file():
        try:
            old = json.loads(mpath.read_text())
        except (OSError, ValueError):
            old = None
        if not resume:
            raise StudyError(f"{out_dir} already holds a study: pass --resume to finish it, or choose another --out")
        if old != man:
            raise StudyError(f"{out_dir} holds a different study (other variants, objects, settings or seed): "
                             f"--resume needs the same inputs; choose another --out")
    elif written:
        raise StudyError(f"{out_dir} holds chunk files but no {MANIFEST}: choose another --out")
    mpath.write_text(json.dumps(man, indent=1, sort_keys=True) + "\n")
    return written if resume else set()


# ----------------------------------------------------------------------------- engines
def _run_local(tasks: list[StudyTask], processes: int, on_done: Callable[[tuple], None], ctx) -> tuple[float, float]:
    """``(start-up s, stop s)`` of a pool of ``processes`` (none for one process). The start-up
    includes :func:`warm_up`: in this process when the workers fork (they inherit it) or run
    here; a spawned worker runs it itself when it starts."""
    if not tasks:
        return 0.0, 0.0
    t0 = time.perf_counter()
    variants = _variants_of(tasks)
    inline = processes <= 1 or len(tasks) <= 1
    forked = ctx.get_start_method() == "fork"
    if inline or forked:
        warm_up(variants)
    if inline:
        start = time.perf_counter() - t0
        for t in tasks:
            on_done(run_task(t))
        return start, 0.0
    with ctx.Pool(processes, initializer=None if forked else warm_up, initargs=() if forked else (variants,)) as pool:
        start = time.perf_counter() - t0
        for res in pool.imap_unordered(worker_task, tasks, chunksize=1):
            on_done(res)
        t_last = time.perf_counter()
    return start, time.perf_counter() - t_last


def _variants_of(tasks: Sequence[StudyTask]) -> list[HandVariant]:
    """The tasks' hand variants, each once, in task order."""
    return list({t.variant.name: t.variant for t in tasks}.values())


def start_ray(address: str | None, num_cpus: int) -> tuple[Any, bool, float]:
    """``(ray module, started here, start-up time s)``: connect to ``address`` or start a local
    Ray of ``num_cpus`` CPUs. Raises :class:`StudyError` when Ray is not installed."""
    try:
        import ray
    except ImportError:
        raise StudyError("--engine ray needs Ray: pip install -r requirements-ray.txt "
                         "(or pip install 'handgrasp_ros[ray]')") from None
    t0 = time.perf_counter()
    started = not ray.is_initialized()
    if started:
        kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "logging_level": "ERROR"}
        if address:
            kw["address"] = address
        else:
            kw["num_cpus"] = num_cpus
        for attempt in range(1, RAY_START_ATTEMPTS + 1):
            try:
                ray.init(**kw)
                break
            except Exception as e:  # noqa: BLE001 - ray.init raises plain Exception on a start-up timeout
                ray.shutdown()  # stops what the failed attempt started
                if attempt == RAY_START_ATTEMPTS:
                    raise StudyError(f"Ray did not start ({RAY_START_ATTEMPTS} attempts): "
                                     f"{str(e).splitlines()[0] if str(e) else type(e).__name__}") from None
    return ray, started, time.perf_counter() - t0


class StudyWorker:
    """One Ray worker of a study: an actor that, when the engine starts, imports the planner and
    builds the hand model of every variant of the study, so that the tasks run on warm workers
    as the local pool's forked ones do (they inherit the imports and the models the parent has
    built; a plain Ray task imported and built them inside the first task each worker ran)."""

    def __init__(self, variants: Sequence[HandVariant] = ()) -> None:
        warm_up(variants)

    def ready(self) -> bool:
        return True

    def run(self, task: StudyTask) -> tuple[int, list[dict[str, Any]], int]:
        return worker_task(task)


def _run_ray(tasks: list[StudyTask], processes: int, address: str | None,
             on_done: Callable[[tuple], None]) -> tuple[float, float]:
    """Run the tasks on one :class:`StudyWorker` actor per CPU (a local Ray of ``processes``
    CPUs, or every CPU of the cluster at ``address``); ``(start-up s, stop s)``: the start-up
    includes the actors' start, the stop a local Ray's shutdown."""
    t0 = time.perf_counter()
    ray, started, _ = start_ray(address, processes)
    try:
        from ray.util import ActorPool

        n = processes if started and not address else max(1, int(ray.cluster_resources().get("CPU", 1)))
        actor = ray.remote(num_cpus=1, max_restarts=0)(StudyWorker)
        variants = _variants_of(tasks)
        workers = [actor.remote(variants) for _ in range(min(n, len(tasks)))]
        ray.get([w.ready.remote() for w in workers])
        start_s = time.perf_counter() - t0
        try:
            for res in ActorPool(workers).map_unordered(lambda w, t: w.run.remote(t), tasks):
                on_done(res)
            t_last = time.perf_counter()
        except ray.exceptions.RayTaskError as e:
            cause = e.as_instanceof_cause()
            if isinstance(cause, HandgraspError):
                raise StudyError(str(cause)) from None
            raise
    finally:
        if started:
            ray.shutdown()
    return start_s, time.perf_counter() - t_last


def run_study(tasks: Sequence[StudyTask], out_dir: str | Path, *, engine: str = "local", processes: int | None = None,
              address: str | None = None, resume: bool = False, seed: int = 0, progress: bool | None = None,
              figure: bool = True) -> StudyResult:
    """Run every task not yet written, then assemble the dataset (see the module docstring).

    Args:
        tasks: from :func:`make_tasks`.
        out_dir: the study folder (created).
        engine: ``local`` or ``ray``.
        processes: worker processes (local; None: every core) or CPUs of a local Ray (None: every core).
        address: Ray cluster address (``ray`` only; None: start a local Ray for the run).
        resume: skip tasks whose chunk file is written (the folder must hold the same study).
        seed: the study seed (recorded in the card; the tasks' seeds derive from it).
        progress: show a progress bar on stderr (None: only on a terminal).
        figure: write ``study.png``.

    Raises:
        StudyError: a bad engine, a folder holding another study, Ray missing, an object that
            cannot be loaded.
    """
    if engine not in ENGINES:
        raise StudyError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if address and engine != "ray":
        raise StudyError("--address is for --engine ray")
    tasks = list(tasks)
    if not tasks:
        raise StudyError("the study has no task")
    processes = (os.cpu_count() or 1) if processes is None else int(processes)
    if processes < 1:
        raise StudyError(f"processes must be >= 1, got {processes}")
    out_dir = Path(out_dir)
    man = manifest(tasks, seed)
    written = _prepare_out_dir(out_dir, man, resume)
    todo = [t for t in tasks if t.index not in written]
    ctx = process_context()  # before the progress bar starts its monitor thread
    from tqdm import tqdm

    tqdm.monitor_interval = 0  # no monitor thread: a later run in this process can still fork

    bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="pair", desc="handgrasp study",
               disable=None if progress is None else not progress, mininterval=0.5, dynamic_ncols=True)
    evaluations = 0
    t_start = time.perf_counter()

    def on_done(res: tuple) -> None:
        nonlocal evaluations
        index, rows, n_eval = res
        write_chunk(out_dir, index, rows)
        evaluations += n_eval
        bar.update(1)
        el = time.perf_counter() - t_start
        bar.set_postfix_str(f"{evaluations / el:.0f} grasps/s" if el > 0 else "")

    try:
        if engine == "local":
            start_s, stop_s = _run_local(todo, processes, on_done, ctx)
        else:
            start_s, stop_s = _run_ray(todo, processes, address, on_done) if todo else (0.0, 0.0)
    finally:
        bar.close()
    wall = time.perf_counter() - t_start - start_s - stop_s
    from handgrasp_ros.study.report import write_outputs

    paths = write_outputs(out_dir, tasks, man, figure=figure)
    n_rows, summary = int(paths.pop("_rows")), paths.pop("_summary")
    return StudyResult(out_dir=out_dir, tasks=len(tasks), run=len(todo), skipped=len(tasks) - len(todo),
                       rows=n_rows, evaluations=evaluations, wall_s=wall, engine_start_s=start_s,
                       engine_stop_s=stop_s,
                       paths=paths, summary=summary)


__all__ = ["ENGINES", "StudyResult", "StudyWorker", "StudyTask", "candidate_row", "make_tasks", "pair_seed", "read_rows",
           "run_study", "run_task", "start_ray", "warm_up"]
