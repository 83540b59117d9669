"""``handgrasp plan``: find how to present an object so the hand holds it with the least pull.

Examples::

    handgrasp plan cylinder:radius=0.035,length=0.1 --mass 0.2 --gravity 0 -1 0
    handgrasp plan ycb:YcbTennisBall --top 5 --rank robust --json

The object and settings options are those of ``handgrasp evaluate`` (its ``--position`` /
``--rpy`` are not taken: the pose is what is planned). Exit 0 when the plan ran, even if nothing
holds (the reason is printed); 2 with one line on stderr for bad input. Plans longer than ~1 s
print a progress line on stderr. Ctrl-C (SIGINT) during the plan ends it with the best found so
far: the results are printed as usual, a line on stderr says it was interrupted, exit 0; a second
Ctrl-C interrupts at once (KeyboardInterrupt).
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from handgrasp_ros.cli.evaluate import add_grasp_options
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.settings import from_args

#: Default search budget (grasp evaluations).
DEFAULT_BUDGET = 250


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="handgrasp plan", description="Plan how to present an object to the hand.")
    p.add_argument("object", help="cylinder:radius=R,length=L | box:size=XxYxZ | sphere:radius=R | capsule:... | "
                                  "polyhedron:seed=N[,n_points=K] | ycb:<Folder> | a mesh file (STL/OBJ/PLY)")
    p.add_argument("--budget", type=int, default=DEFAULT_BUDGET,
                   help=f"grasp evaluations of the search (default {DEFAULT_BUDGET})")
    add_plan_options(p)
    p.add_argument("--strategy", choices=("ours", "random", "anneal"), default="ours",
                   help="search (default ours: geometric seeds + cross-entropy); random / anneal: the baselines")
    p.add_argument("--seed", type=int, default=0, help="seed of the random draws (default 0)")
    add_grasp_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    return p


def add_plan_options(p: argparse.ArgumentParser, top: int = 20, robust_top: int = 8) -> None:
    """The options of what a plan keeps, how it scores and ranks (``handgrasp plan`` and
    ``handgrasp study``): :func:`plan_options` reads them."""
    p.add_argument("--top", type=int, default=top, help=f"distinct candidates kept (default {top})")
    p.add_argument("--robust-top", type=int, default=robust_top,
                   help=f"candidates given a hold probability (default {robust_top})")
    p.add_argument("--robust-samples", type=int, default=25,
                   help="perturbed presentations per hold probability the ranking uses (default 25)")
    p.add_argument("--fresh-samples", type=int, default=25,
                   help="fresh perturbed presentations of each reported hold probability, independent of the "
                        "ones that ranked it (default 25)")
    p.add_argument("--probability-floor", type=float, default=0.9,
                   help="with --rank wearer, the hold probability a grasp needs to rank as robust (default 0.9)")
    p.add_argument("--raw-samples", action="store_true",
                   help="judge each perturbed presentation where it falls (default: pushed out of the palm and thumb first)")
    p.add_argument("--sigma-position", type=float, default=0.005, help="presentation noise, m (default 0.005)")
    p.add_argument("--sigma-rotation", type=float, default=0.05, help="orientation noise, rad (default 0.05)")
    p.add_argument("--sigma-mu", type=float, default=0.1, help="friction noise (default 0.1)")
    p.add_argument("--rank", choices=("wearer", "tension", "robust", "epsilon"), default="wearer",
                   help="wearer (default): holds in limit, hold probability >= the floor, the least pull safe "
                        "under the perturbations, the least pull; tension: holds, in limit, least tension; "
                        "robust: hold probability first; epsilon: epsilon before tension")


def plan_options(args: argparse.Namespace, **more):
    """The :class:`~handgrasp_ros.planning.PlanOptions` of :func:`add_plan_options`' options (and
    ``more`` fields), checked: HandgraspError naming the first bad one."""
    from handgrasp_ros.planning import PlanOptions

    check_robustness_args(args)
    options = PlanOptions(top=args.top, robust_top=min(args.robust_top, args.top), robust_samples=args.robust_samples,
                          fresh_samples=args.fresh_samples, sigma_position_m=args.sigma_position,
                          sigma_rotation_rad=args.sigma_rotation, sigma_mu=args.sigma_mu, rank=args.rank,
                          probability_floor=args.probability_floor, push_out=not args.raw_samples, **more)
    options.check()
    return options


def format_plan(d: dict) -> str:
    """A readable table of a plan (the dict of GraspPlan.to_dict())."""
    lines = [f"object   {d['object']}: {d['evaluations']} poses tried + {d['robust_evaluations']} robustness samples "
             f"in {d['time_s']:.2f} s (first holding grasp after "
             + ("none" if d["first_hold_evaluation"] is None else str(d["first_hold_evaluation"])) + ")"]
    lines.append(f"{'#':>2} {'position m (palm frame)':<26} {'rpy rad':<22} {'holds':<5} {'tension N':>9} "
                 f"{'% limit':>7} {'P(hold)':>7} {'95% CI':>9} {'epsilon':>8}  reason")

    def num(v, fmt):
        return "-" if v is None else format(v, fmt)

    def ci(v):
        return "-" if v is None else f"{v[0]:.2f}-{v[1]:.2f}"

    for i, c in enumerate(d["candidates"]):
        pos = " ".join(f"{v:+.4f}" for v in c["position_m"])
        rpy = " ".join(f"{v:+.3f}" for v in c["rpy_rad"])
        ratio = None if c["cable_tension_ratio"] is None else 100 * c["cable_tension_ratio"]
        lines.append(f"{i + 1:>2} {pos:<26} {rpy:<22} {'yes' if c['holds'] else 'no':<5} "
                     f"{num(c['cable_tension_N'], '9.2f'):>9} {num(ratio, '7.0f'):>7} "
                     f"{num(c['hold_probability'], '7.2f'):>7} {ci(c.get('hold_probability_ci95')):>9} "
                     f"{num(c['epsilon'], '8.4f'):>8}  {c['reason_code']}")
    lines.append(f"plan     {'holds' if d['holds'] else 'NOTHING HOLDS'}: {d['reason']}")
    return "\n".join(lines)


class Progress:
    """Writes ``handgrasp plan: NAME: N/M evaluations`` on stderr, once the plan has run ~1 s and
    then at most once a second."""

    def __init__(self, name: str, after_s: float = 1.0) -> None:
        self.name, self.after_s = name, after_s
        self.next_t = time.perf_counter() + after_s

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if now >= self.next_t:
            self.next_t = now + 1.0
            print(f"handgrasp plan: {self.name}: {done}/{total} evaluations", file=sys.stderr, flush=True)


def check_robustness_args(args: argparse.Namespace) -> None:
    """The presentation noise of the hold probability (--sigma-position m, --sigma-rotation rad,
    --sigma-mu) must be finite and >= 0; HandgraspError naming the option otherwise."""
    for name in ("sigma_position", "sigma_rotation", "sigma_mu"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v >= 0):
            raise HandgraspError(f"--{name.replace('_', '-')} must be a finite number >= 0, got {v}")


class Interrupt:
    """While entered, the first SIGINT asks the plan to stop (``stop()`` then returns
    ``interrupted``) and restores Python's default handler, so a second one raises
    KeyboardInterrupt at once. The previous handler is restored on exit (main thread only)."""

    def __init__(self) -> None:
        self.hit = False

    def _handler(self, signum, frame) -> None:
        self.hit = True
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def __call__(self) -> str | None:
        return "interrupted" if self.hit else None

    def __enter__(self) -> Interrupt:
        self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        signal.signal(signal.SIGINT, self._previous)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        settings = from_args(args)
        if args.budget < 1:
            raise HandgraspError(f"--budget must be >= 1 evaluation, got {args.budget}")
        from handgrasp_ros.hand.config import load_hand_config
        from handgrasp_ros.kinematics.model import HandKinematics
        from handgrasp_ros.objects.spec import load_object, parse_object_string
        from handgrasp_ros.planning import plan_grasps

        spec = parse_object_string(args.object, ycb_root=args.ycb_root)
        for key, value in (("mass", args.mass), ("density", args.density), ("mesh_scale", args.mesh_scale)):
            if value is not None:
                spec[key] = value
        kin = HandKinematics(load_hand_config(args.hand_config))
        obj = load_object(spec, base_dir=Path.cwd())
        options = plan_options(args, strategy=args.strategy, seed=args.seed)
        with Interrupt() as interrupt:
            plan = plan_grasps(kin, obj, settings, args.budget, options, progress=Progress(obj.name), stop=interrupt)
    except HandgraspError as e:
        print(f"handgrasp plan: error: {e}", file=sys.stderr)
        return 2
    if plan.stopped is not None:
        print(f"handgrasp plan: {obj.name}: interrupted after {plan.evaluations} of {args.budget} evaluations "
              f"and {plan.robust_evaluations} robustness samples: the best found so far", file=sys.stderr, flush=True)
    d = plan.to_dict()
    print(json.dumps(d, allow_nan=False) if args.json else format_plan(d))
    return 0


if __name__ == "__main__":
    sys.exit(main())
