"""FABRIK vs Pinocchio DLS on the same 10,000 reachable targets; FK of the whole hand per call.

Targets: FK of random joint angles within the limits, cycling over the five fingers (so
every target is reachable). Each solver is timed per call with ``time.perf_counter``.
``run()`` returns a dict; ``python bench/bench_ik.py`` prints a table.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from handgrasp_ros.hand.config import load_hand_config  # noqa: E402
from handgrasp_ros.kinematics.dls import DlsSolver  # noqa: E402
from handgrasp_ros.kinematics.fabrik import FabrikSolver  # noqa: E402
from handgrasp_ros.kinematics.model import HandKinematics  # noqa: E402


def _time_solver(solve, targets) -> dict:
    ts = np.empty(len(targets))
    ok = 0
    its = np.empty(len(targets))
    for i, (name, t) in enumerate(targets):
        t0 = time.perf_counter()
        r = solve(name, t)
        ts[i] = time.perf_counter() - t0
        ok += bool(r.reachable)
        its[i] = r.iterations
    ts *= 1e6
    return {"success": ok / len(targets), "median_us": float(np.median(ts)), "p99_us": float(np.percentile(ts, 99)),
            "mean_us": float(ts.mean()), "median_iterations": float(np.median(its))}


def run(n: int = 10_000, seed: int = 0, tolerance: float = 1e-4) -> dict:
    config = load_hand_config()
    kin = HandKinematics(config)
    fabrik = FabrikSolver(config, tolerance=tolerance)
    dls = DlsSolver(kin, tolerance=tolerance)
    rng = np.random.default_rng(seed)
    names = config.finger_names
    targets = []
    for i in range(n):
        c = fabrik.chains[names[i % len(names)]]
        targets.append((c.name, c.tip_palm(rng.uniform(c.lo, c.hi))))
    out = {"targets": n, "tolerance_m": tolerance,
           "fabrik": _time_solver(fabrik.solve, targets), "dls": _time_solver(dls.solve, targets)}
    q = kin.angles_from_folds(0.5)
    tf = np.empty(5000)
    for i in range(tf.size):
        t0 = time.perf_counter()
        kin.fingertip_positions(q)
        tf[i] = time.perf_counter() - t0
    out["fk_hand_median_us"] = float(np.median(tf) * 1e6)
    return out


def main() -> None:
    r = run()
    print(f"IK on {r['targets']} reachable targets (tolerance {r['tolerance_m']:g} m), all five fingers")
    print(f"{'solver':<16}{'success':>10}{'median us':>12}{'p99 us':>10}{'mean us':>10}{'med. iter':>11}")
    for key, label in (("fabrik", "FABRIK"), ("dls", "Pinocchio DLS")):
        s = r[key]
        print(f"{label:<16}{100 * s['success']:>9.2f}%{s['median_us']:>12.1f}{s['p99_us']:>10.1f}{s['mean_us']:>10.1f}"
              f"{s['median_iterations']:>11.0f}")
    print(f"FK of the whole hand (HandKinematics.fingertip_positions), median: {r['fk_hand_median_us']:.2f} us")


if __name__ == "__main__":
    main()
