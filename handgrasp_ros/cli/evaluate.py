"""``handgrasp evaluate``: close the hand on an object, analyse the grasp, print the verdict.

Examples::

    handgrasp evaluate cylinder:radius=0.035,length=0.1 --position 0.065 0 -0.052 --rpy 1.5708 0 0
    handgrasp evaluate polyhedron:seed=7 --position 0.07 0 -0.045 --json
    handgrasp evaluate ycb:YcbTennisBall --gravity 0 0 -1

Exit code 0 for every analysed grasp (even one that does not hold); 2 with one line on
stderr for bad input (a bad object, file or parameter).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.resources import ycb_dir
from handgrasp_ros.settings import add_arguments, from_args

DEFAULT_YCB_ROOT = ycb_dir()  # the objects shipped in data/ycb/


def add_grasp_options(p: argparse.ArgumentParser) -> None:
    """The object and analysis options every grasp command takes (``evaluate``, ``plan``, ``study``)."""
    p.add_argument("--mass", type=float, help="object mass, kg (default: density x volume; YCB: its model.urdf)")
    p.add_argument("--density", type=float, help="object density, kg/m^3 (default 1000)")
    p.add_argument("--mesh-scale", type=float, help="mesh file units -> m (0.001 for a millimetre STL)")
    p.add_argument("--ycb-root", type=Path, default=DEFAULT_YCB_ROOT, help="folder of YCB objects for ycb:<Folder>")
    p.add_argument("--hand-config", type=Path, help="hand description YAML (default: the package's raptor_hand.yaml)")
    add_arguments(p)  # every setting of handgrasp_ros.settings, its default and its check


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="handgrasp evaluate", description="Close the hand on an object and analyse the grasp.")
    p.add_argument("object", help="cylinder:radius=R,length=L | box:size=XxYxZ | sphere:radius=R | capsule:... | "
                                  "polyhedron:seed=N[,n_points=K] | ycb:<Folder> | a mesh file (STL/OBJ/PLY)")
    p.add_argument("--position", nargs=3, type=float, metavar=("X", "Y", "Z"), default=(0.065, 0.0, -0.052),
                   help="object position in the palm frame, m (default: under the palm, in front)")
    p.add_argument("--rpy", nargs=3, type=float, metavar=("R", "P", "Y"), default=(0.0, 0.0, 0.0),
                   help="object orientation in the palm frame, rad (URDF roll-pitch-yaw)")
    add_grasp_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    return p


def object_spec(args: argparse.Namespace) -> dict:
    from handgrasp_ros.objects.spec import parse_object_string

    spec = parse_object_string(args.object, ycb_root=args.ycb_root)
    spec["position"] = list(args.position)
    spec["orientation_rpy"] = list(args.rpy)
    for key, value in (("mass", args.mass), ("density", args.density), ("mesh_scale", args.mesh_scale)):
        if value is not None:
            spec[key] = value
    return spec


def format_table(d: dict) -> str:
    """A readable report of one evaluation (the dict of GraspEvaluation.to_dict())."""
    o = d["object"]
    lines = [f"object   {o['name']} ({o['kind']}), mass {o['mass_kg']:.3f} kg, centroid "
             + " ".join(f"{v:+.4f}" for v in o["centroid_m"]) + " m (palm frame)"]
    lines.append(f"{'finger':<8} {'status':<22} {'s_contact':>9} {'s_stop':>7}  {'normal N':>9} {'tension N':>9}")
    tension = (d.get("tension") or {}).get("tensions_N", {})
    normal: dict[str, float] = d["normal_forces_N"]  # per finger: grasp.finger_wrenches.finger_normal_forces
    for name, fr in d["fingers"].items():
        sc = "-" if fr["s_contact"] is None else f"{fr['s_contact']:.4f}"
        lines.append(f"{name:<8} {fr['status']:<22} {sc:>9} {fr['s_stop']:7.4f}  "
                     f"{normal.get(name, 0.0):9.3f} {tension.get(name, 0.0):9.3f}")
    if "palm" in normal:
        lines.append(f"{'palm':<8} {'contact':<22} {'-':>9} {'-':>7}  {normal['palm']:9.3f} {'-':>9}")
    t = d.get("tension")
    eps = "-" if d["epsilon"] is None else f"{d['epsilon']:.4g}"
    lines.append(f"contacts {d['num_contacts']}   holds {'yes' if d['holds'] else 'no'}   "
                 f"force closure {'yes' if d['force_closure'] else 'no'}   epsilon {eps}")
    if t:
        lines.append(f"cable    total {t['total_N']:.2f} N = {100 * t['ratio']:.0f}% of the wearer's fatigue-free "
                     f"limit {t['limit_N']:.1f} N")
    lines.append(f"verdict  {d['level']}: {d['reason']}  [cone {d['cone_decided']}, solver {d['solver']}]")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        settings = from_args(args)
        from handgrasp_ros.evaluation import evaluate_grasp
        from handgrasp_ros.hand.config import load_hand_config
        from handgrasp_ros.kinematics.model import HandKinematics
        from handgrasp_ros.objects.spec import load_object

        kin = HandKinematics(load_hand_config(args.hand_config))
        obj = load_object(object_spec(args), base_dir=Path.cwd())
        d = evaluate_grasp(kin, obj, settings).to_dict()
    except HandgraspError as e:
        print(f"handgrasp evaluate: error: {e}", file=sys.stderr)
        return 2
    print(json.dumps(d, allow_nan=True) if args.json else format_table(d))
    return 0


def build_batch_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="handgrasp batch",
                                description="Evaluate N seeded random polyhedra x a few poses on every core; one CSV row per grasp.")
    p.add_argument("--polyhedra", type=int, default=1000, help="number of seeded polyhedra (default 1000)")
    p.add_argument("--seed0", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--n-points", type=int, default=12, help="points of each random hull (default 12)")
    p.add_argument("--scale", nargs=3, type=float, default=(0.03, 0.045, 0.03), metavar=("SX", "SY", "SZ"),
                   help="half-extents of the polyhedra, m (default 0.03 0.045 0.03, as config/demo.yaml)")
    p.add_argument("--poses", type=int, default=None,
                   help="use the first K of the built-in poses (default all 4: the demo placements + one turned)")
    p.add_argument("--processes", type=int, default=None, help="worker processes (default: every core)")
    add_arguments(p)
    p.add_argument("--hand-config", type=Path)
    p.add_argument("-o", "--output", type=Path, default=Path("out/batch.csv"), help="CSV file (default out/batch.csv)")
    return p


def batch_main(argv: Sequence[str] | None = None) -> int:
    """``handgrasp batch``: many grasps on every core, one CSV row per grasp; prints grasps/s and a summary."""
    import time
    from collections import Counter

    args = build_batch_parser().parse_args(argv)
    try:
        settings = from_args(args)
        if args.polyhedra < 1:
            raise HandgraspError(f"--polyhedra must be >= 1, got {args.polyhedra}")
        from handgrasp_ros.batch import DEFAULT_POSES, evaluate_jobs, polyhedron_jobs, write_csv

        poses = DEFAULT_POSES[: args.poses] if args.poses else DEFAULT_POSES
        if not poses:
            raise HandgraspError("--poses must be >= 1")
        jobs = polyhedron_jobs(args.polyhedra, poses, args.seed0, args.n_points, args.scale)
        t0 = time.perf_counter()
        rows = evaluate_jobs(jobs, settings, processes=args.processes, hand_config=args.hand_config)
        dt = time.perf_counter() - t0
        write_csv(rows, args.output)
    except HandgraspError as e:
        print(f"handgrasp batch: error: {e}", file=sys.stderr)
        return 2
    levels = Counter(r["level"] for r in rows)
    print(f"{len(rows)} grasps ({args.polyhedra} polyhedra x {len(poses)} poses) in {dt:.2f} s = "
          f"{len(rows) / dt:.1f} grasps/s; " + ", ".join(f"{k} {v}" for k, v in sorted(levels.items()))
          + f"; rows in {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
