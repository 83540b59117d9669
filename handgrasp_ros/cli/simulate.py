"""``handgrasp simulate``: the dynamic check of one grasp in MuJoCo.

Examples::

    handgrasp simulate cylinder:radius=0.035,length=0.1 --mass 0.2 --position 0.045 0 -0.06 --rpy 1.5708 0 0 --gravity 0 -1 0
    handgrasp simulate sphere:radius=0.03 --position 0.04 0.0075 -0.043 --pull 20 --json

Closes the hand on the object as ``handgrasp evaluate`` does, then runs the protocol of
``handgrasp_ros.simulation.protocol`` (hold, close at 1 N, pull, release, 2 s) at the pull the
suite reports (``--pull`` to choose it; ``--transmission`` to split it). Exit 0 when the simulation
ran (held or not), 2 with one line for bad input.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

from handgrasp_ros.cli import evaluate as evaluate_cli
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.settings import from_args


def build_parser():
    p = evaluate_cli.build_parser()
    p.prog = "handgrasp simulate"
    p.description = "Close the hand on an object and check in MuJoCo whether it holds."
    p.add_argument("--pull", type=float, help="the wearer's pull, N (default: the pull the suite reports)")
    p.add_argument("--hold-time", type=float, default=2.0, help="seconds the released object must stay (default 2)")
    p.add_argument("--record", type=Path, help="write a Rerun recording of the simulation to this .rrd file")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        settings = from_args(args)
        if args.pull is not None and not (args.pull >= 0 and args.pull < float("inf")):
            raise HandgraspError(f"--pull must be finite and >= 0 N, got {args.pull}")
        if not args.hold_time > 0:
            raise HandgraspError(f"--hold-time must be > 0 s, got {args.hold_time}")
        from handgrasp_ros.evaluation import evaluate_grasp
        from handgrasp_ros.hand.config import load_hand_config
        from handgrasp_ros.kinematics.model import HandKinematics
        from handgrasp_ros.objects.spec import load_object
        from handgrasp_ros.simulation.grasp_check import simulate_evaluation
        from handgrasp_ros.simulation.protocol import Protocol

        kin = HandKinematics(load_hand_config(args.hand_config))
        obj = load_object(evaluate_cli.object_spec(args), base_dir=Path.cwd())
        evaluation = evaluate_grasp(kin, obj, settings)
        protocol = Protocol(hold_s=args.hold_time, record_hz=60.0 if args.record else 0.0)
        transmission = None if settings.transmission == "hand" else settings.transmission
        pull, sim = simulate_evaluation(kin, evaluation, args.pull, transmission, protocol)
        if args.record:
            from handgrasp_ros.viz.simulation_log import record_simulation

            record_simulation(kin, evaluation.object, sim, args.record)
    except HandgraspError as e:
        print(f"handgrasp simulate: error: {e}", file=sys.stderr)
        return 2
    d = {"object": evaluation.object.name, "verdict": evaluation.result.reason_code.value,
         "pull_N": pull, **sim.to_dict()}
    if args.json:
        print(json.dumps(d, allow_nan=True))
    else:
        print(f"object   {d['object']}   suite's verdict {d['verdict']}   pull {pull:.2f} N")
        print("tensions " + "  ".join(f"{f} {t:.2f} N" for f, t in sim.tensions_N.items()))
        print(f"contacts {len(sim.contacts)} at the end; creep {1e3 * sim.creep_m_per_s:.3f} mm/s")
        print(("HELD     " if sim.held else "DROPPED  ") + sim.reason)
    return 0
