"""``handgrasp study``: which hand variant holds which objects with the least pull.

Examples::

    handgrasp study ycb:all --out out/study                        # config/variants.yaml x the 16 YCB objects
    handgrasp study ycb:YcbTennisBall polyhedron:seed=3 --variant s1.0_pla --variant s1.2_rubber
    handgrasp study ycb:all --engine ray --processes 2             # a local Ray of 2 CPUs for the run
    handgrasp study ycb:all --engine ray --address 10.0.0.5:6379   # an existing Ray cluster
    handgrasp study ycb:all --out out/study --resume               # finish a run that was stopped

Every (variant, object) pair is planned (``handgrasp plan``'s planner, ``--budget`` evaluations)
and its top ``--top`` candidates become rows of ``<out>/grasps.parquet``; the card
``dataset.json``, ``summary.csv`` and ``study.png`` go beside it (:mod:`handgrasp_ros.study`).
Objects are ``handgrasp evaluate``'s object strings; ``ycb:all`` is every folder of
``--ycb-root``. The hand is held thumb up (``--gravity 0 -1 0``) unless told otherwise. A
variant's ``mu`` overrides ``--mu``. Exit 0 when the study ran (even if nothing holds), 2 with
one line on stderr for bad input, 130 when interrupted (``--resume`` finishes it).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from handgrasp_ros.cli.evaluate import add_grasp_options
from handgrasp_ros.cli.plan import add_plan_options, plan_options
from handgrasp_ros.exceptions import HandgraspError, StudyError
from handgrasp_ros.settings import from_args

#: Default search budget per pair (grasp evaluations).
DEFAULT_BUDGET = 100


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="handgrasp study", description="Hand variants x objects -> planned grasps "
                                "-> a Parquet dataset, its card, a summary table and a figure.")
    p.add_argument("objects", nargs="+", help="object strings (as handgrasp evaluate takes), ycb:all for every "
                                              "YCB folder of --ycb-root")
    p.add_argument("--variants", type=Path, help="variants file (default: the package's config/variants.yaml)")
    p.add_argument("--variant", action="append", default=None, metavar="NAME",
                   help="study only this variant of the file (repeatable)")
    p.add_argument("--out", type=Path, default=Path("out/study"), help="study folder (default out/study)")
    p.add_argument("--resume", action="store_true", help="skip the pairs already written in --out")
    p.add_argument("--engine", choices=("local", "ray"), default="local",
                   help="local: multiprocessing (default); ray: a Ray cluster (--address) or a local one")
    p.add_argument("--processes", type=int, default=None,
                   help="local worker processes, or CPUs of a local Ray (default: every core)")
    p.add_argument("--address", help="address of an existing Ray cluster (with --engine ray)")
    p.add_argument("--budget", type=int, default=DEFAULT_BUDGET,
                   help=f"grasp evaluations of each pair's search (default {DEFAULT_BUDGET})")
    add_plan_options(p, top=5, robust_top=1)
    p.add_argument("--seed", type=int, default=0, help="study seed; each pair's seed is derived from it (default 0)")
    add_grasp_options(p)
    bar = p.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None, help="always show a progress bar")
    bar.add_argument("--no-progress", dest="progress", action="store_false", help="never show a progress bar")
    p.add_argument("--no-figure", action="store_true", help="do not write study.png")
    return p


def expand_objects(objects: Sequence[str], ycb_root: Path) -> list[str]:
    """``ycb:all`` -> ``ycb:<Folder>`` for every folder of ``ycb_root`` holding a model (sorted)."""
    out: list[str] = []
    for text in objects:
        if text.strip().lower() == "ycb:all":
            folders = sorted(d.name for d in Path(ycb_root).iterdir() if d.is_dir()) if Path(ycb_root).is_dir() else []
            if not folders:
                raise StudyError(f"ycb:all: no object folder in {ycb_root}")
            out += [f"ycb:{f}" for f in folders]
        else:
            out.append(text)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        settings = from_args(args)
        for name, least in (("budget", 1), ("top", 1), ("robust_top", 0), ("robust_samples", 1), ("fresh_samples", 1)):
            if getattr(args, name) < least:
                raise StudyError(f"--{name.replace('_', '-')} must be >= {least}, got {getattr(args, name)}")
        if args.processes is not None and args.processes < 1:
            raise StudyError(f"--processes must be >= 1, got {args.processes}")
        if args.address and args.engine != "ray":
            raise StudyError("--address needs --engine ray")
        from handgrasp_ros.hand.variants import load_variants, make_variant
        from handgrasp_ros.study import make_tasks, run_study
        from handgrasp_ros.study.report import format_summary

        if args.hand_config is not None:
            if args.variants is not None:
                raise StudyError("give --variants or --hand-config, not both")
            import yaml

            from handgrasp_ros.hand.config import load_hand_config

            load_hand_config(args.hand_config)  # named errors of the file itself
            variants = [make_variant("base", {}, yaml.safe_load(args.hand_config.read_text()),
                                     args.hand_config.resolve())]
        else:
            variants = load_variants(args.variants)
        if args.variant:
            known = [v.name for v in variants]
            unknown = [n for n in args.variant if n not in known]
            if unknown:
                raise StudyError(f"--variant {unknown[0]!r} is not in the variants file (known: {', '.join(known)})")
            variants = [v for v in variants if v.name in args.variant]
        objects = expand_objects(args.objects, args.ycb_root)
        options = plan_options(args)
        overrides = {k: v for k, v in (("mass", args.mass), ("density", args.density),
                                        ("mesh_scale", args.mesh_scale)) if v is not None}
        tasks = make_tasks(variants, objects, settings, args.budget, options, seed=args.seed,
                           ycb_root=args.ycb_root, base_dir=Path.cwd(), overrides=overrides)
        from handgrasp_ros.objects.spec import load_object

        for t in tasks[: len(objects)]:  # a bad mesh file or field: one line now, not from a worker later
            try:
                load_object(t.spec, base_dir=Path.cwd())
            except HandgraspError as e:
                raise StudyError(f"object {t.object_spec!r}: {e}") from None
        result = run_study(tasks, args.out, engine=args.engine, processes=args.processes, address=args.address,
                           resume=args.resume, seed=args.seed, progress=args.progress, figure=not args.no_figure)
    except HandgraspError as e:
        print(f"handgrasp study: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"handgrasp study: interrupted; the pairs written are kept: rerun with --resume --out {args.out}",
              file=sys.stderr)
        return 130
    print(format_summary(result.summary))
    rate = f"{result.grasps_per_s:.0f} grasps/s" if result.run else "nothing left to run"
    print(f"study    {result.tasks} pairs ({result.run} run, {result.skipped} already written), {result.rows} rows; "
          f"{result.evaluations} grasp evaluations in {result.wall_s:.1f} s ({rate}; engine start "
          f"{result.engine_start_s:.1f} s, stop {result.engine_stop_s:.1f} s)")
    for name, path in result.paths.items():
        print(f"{name:<8} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
