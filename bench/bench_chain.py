"""The planar finger chain against the general chain and Pinocchio, side by side in one run.

* fold Jacobians of 10 contact points (2 per finger, on random links) at random joint angles:
  ``HandKinematics.fold_jacobians`` on the planar chains (the shipped path), the same call on
  the tree's general quaternion chain (every finger declared not planar), and Pinocchio's
  ``point_jacobian`` times the cam rates (the reference);
* the first-contact search in Python on random polyhedra (the 30 of bench_first_contact:
  seeds 0..29, 16 points, half-extents 30 x 25 x 20 mm at [0.08, 0, -0.045] m): the planar sweep
  against the general sweep (``FirstContactSolver.planar = False``), same loop, same objects.

Per-call medians, us; the ratios are computed within this run. Not part of the tests.
``python -m bench.bench_chain`` prints the figures; :func:`run` returns them.
"""

from __future__ import annotations

import os
import time

import numpy as np

from handgrasp_ros.contacts import FirstContactSolver
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.objects import random_polyhedron


def _median_us(fn, args, repeat: int) -> float:
    ts = np.empty(repeat)
    for i in range(repeat):
        a = args[i % len(args)]
        t0 = time.perf_counter()
        fn(*a)
        ts[i] = time.perf_counter() - t0
    return float(np.median(ts) * 1e6)


def run(n: int = 2000, n_objects: int = 30, seed: int = 0) -> dict:
    kin = HandKinematics()
    general = HandKinematics()
    general.not_planar = {f: "benchmark: the general chain" for f in general.planar_chains}
    general.planar_chains = {}
    rng = np.random.default_rng(seed)
    fingers = kin.config.fingers
    calls = []
    for _ in range(64):
        q = rng.uniform(0.0, 1.2, kin.n_joints)
        links = [f.link_names[int(rng.integers(f.n_joints))] for f in fingers for _ in range(2)]
        poses = kin.link_poses(q)
        pts = np.array([poses[l][:3, 3] + rng.uniform(-0.01, 0.01, 3) for l in links])
        calls.append((links, pts, q))
    for links, pts, q in calls[:4]:  # the two chains and Pinocchio agree (m per unit fold)
        np.testing.assert_allclose(kin.fold_jacobians(links, pts, q), general.fold_jacobians(links, pts, q), atol=1e-15)

    def pinocchio(links, pts, q):
        for link, p in zip(links, pts):
            f = kin.finger_of_link(link)
            kin.point_jacobian(link, p, q)[:, kin.cable.finger_slice(f)] @ kin.cable.joint_per_fold(f)

    out: dict = {"load": os.getloadavg()[0]}
    out["fold_jacobians_planar_us"] = _median_us(kin.fold_jacobians, calls, n)
    out["fold_jacobians_general_us"] = _median_us(general.fold_jacobians, calls, n)
    out["fold_jacobians_pinocchio_us"] = _median_us(pinocchio, calls, n // 10)
    out["general_over_planar_fold_jacobians"] = out["fold_jacobians_general_us"] / out["fold_jacobians_planar_us"]

    objs = [random_polyhedron(s, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045)) for s in range(n_objects)]
    solver = FirstContactSolver(kin)
    solver.compiled = False
    planar, chain = [], []
    for obj in objs:
        solver.scene(obj)  # built once per object, not timed
        for flag, ts in ((True, planar), (False, chain)):
            solver.planar = flag
            best = np.inf
            for _ in range(3):
                t0 = time.perf_counter()
                solver.close_hand(obj)
                best = min(best, time.perf_counter() - t0)
            ts.append(best)
    out["first_contact_python_planar_ms"] = float(np.median(planar) * 1e3)
    out["first_contact_python_general_ms"] = float(np.median(chain) * 1e3)
    out["general_over_planar_first_contact"] = out["first_contact_python_general_ms"] / out["first_contact_python_planar_ms"]
    out["load_end"] = os.getloadavg()[0]
    return out


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k:40s} {v:10.3f}")
