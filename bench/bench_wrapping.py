"""Closing a tendon hand (the links beyond the first contact keep curling) against today's first contact.

``python -m bench.bench_wrapping [--repeats 3]``

The same presentations for both, side by side in one process: random presentations of polyhedra
(seeds 9901-9910, ``random_polyhedron_jobs``, 4 poses each) and the README cup. Per hand: the
wall time of :func:`~handgrasp_ros.contacts.search.close_hand` (the cam-coupled fingers' certified
first contact) and of :func:`~handgrasp_ros.contacts.wrapping.wrap_hand` (every finger's tendon
closing, certified per link); the contacts each makes. Target: the wrapping within 3x.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args(argv)
    from handgrasp_ros.batch import random_polyhedron_jobs
    from handgrasp_ros.contacts.search import close_hand
    from handgrasp_ros.contacts.wrapping import wrap_hand
    from handgrasp_ros.kinematics.model import HandKinematics
    from handgrasp_ros.objects.spec import load_object

    kin = HandKinematics()
    specs = random_polyhedron_jobs(range(9901, 9911), 4, rng_seed=9900)
    specs.append({"shape": "cylinder", "radius": 0.035, "length": 0.1, "mass": 0.2, "position": [0.045, 0.0, -0.06],
                  "orientation_rpy": [math.pi / 2, 0.0, 0.0]})
    objs = [load_object(s) for s in specs]
    for o in objs[:3]:  # warm: the scene and the compiled kernel
        close_hand(kin, o)
        wrap_hand(kin, o)
    t_c, t_w, n_c, n_w, wrapped = [], [], [], [], 0
    for o in objs:
        best_c = best_w = math.inf
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            cl = close_hand(kin, o)
            t1 = time.perf_counter()
            w = wrap_hand(kin, o)
            t2 = time.perf_counter()
            best_c, best_w = min(best_c, t1 - t0), min(best_w, t2 - t1)
        t_c.append(best_c)
        t_w.append(best_w)
        n_c.append(len(cl.contacts))
        n_w.append(sum(len(r.contacts) for r in w.values()))
        wrapped += sum(len(r.touching) > 1 for r in w.values())
    ratio = statistics.median(w / c for w, c in zip(t_w, t_c))
    print(f"{len(objs)} presentations, best of {a.repeats} each")
    print(f"  close_hand (coupled first contact): median {1e3 * statistics.median(t_c):.2f} ms per hand")
    print(f"  wrap_hand (tendon closing):         median {1e3 * statistics.median(t_w):.2f} ms per hand")
    print(f"  ratio wrap / close, median over presentations: {ratio:.2f}x (target <= 3x)")
    print(f"  contacts per hand: coupled median {statistics.median(n_c)}, tendon median {statistics.median(n_w)}; "
          f"fingers with more than one link touching: {wrapped} of {5 * len(objs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
