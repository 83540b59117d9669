"""Benchmark of the grasp QP and analysis (a script, not a test).

``run()`` returns a dict; ``python bench/bench_grasp_qp.py`` prints a table.
"QP" rows: min_norm_forces (exact NNLS path, OSQP fallback). Problems: ~200 random feasible 5-contact hard-finger sets (contacts on a 3 cm sphere,
inward-ish normals, random gravity direction, 0.05-0.5 kg), mu = 0.5.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from grasp_helpers import random_contacts  # noqa: E402
from scipy.optimize import minimize  # noqa: E402
from test_grasp_equilibrium import socp_min_norm  # noqa: E402

from handgrasp_ros.grasp import analyse_grasp, grasp_map, gravity_wrench  # noqa: E402
from handgrasp_ros.grasp.contact_frame import contact_bases  # noqa: E402
from handgrasp_ros.grasp.contact_model import HARD_FINGER  # noqa: E402
from handgrasp_ros.grasp.equilibrium import min_norm_forces  # noqa: E402
from handgrasp_ros.grasp.force_closure import force_closure_rank, primitive_wrenches  # noqa: E402
from handgrasp_ros.grasp.quality import ferrari_canny_epsilon, wrench_hull_volume  # noqa: E402

MU = 0.5


def _problems(n=200, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        cs = random_contacts(5, rng)
        p = np.array([c.point for c in cs])
        nn = np.array([c.normal for c in cs])
        G = grasp_map(p, nn, np.zeros(3))
        mass = rng.uniform(0.05, 0.5)
        w = gravity_wrench(mass, rng.normal(size=3))
        exact = socp_min_norm(G, w, MU)
        if exact is None or exact > 50 * np.linalg.norm(w[:3]):
            continue
        out.append((cs, G, contact_bases(nn), w, exact, mass))
    return out


def run(n: int = 200) -> dict:
    probs = _problems(n)
    res: dict = {"n_problems": len(probs)}
    for m in (4, 8, 16):
        cone = HARD_FINGER.cone(MU, m)
        gaps, times = [], []
        for _, G, B, w, exact, _ in probs:
            t0 = time.perf_counter()
            r = min_norm_forces(G, B, HARD_FINGER, cone, w)
            times.append(time.perf_counter() - t0)
            if r.feasible:
                gaps.append(np.linalg.norm(r.f) / exact - 1.0)
        res[f"osqp_m{m}"] = {"median_gap": float(np.median(gaps)), "max_gap": float(np.max(gaps)),
                             "feasible": len(gaps), "median_time_s": float(np.median(times))}
    ct = []
    for _, G, _, w, _, _ in probs:
        t0 = time.perf_counter()
        socp_min_norm(G, w, MU)
        ct.append(time.perf_counter() - t0)
    res["clarabel_socp"] = {"median_time_s": float(np.median(ct))}
    # SLSQP on the same pyramid (m = 8) problems
    cone = HARD_FINGER.cone(MU, 8)
    Ab = np.kron(np.eye(5), cone.A)
    st, sgap = [], []
    for _, G, _, w, exact, _ in probs[:50]:
        t0 = time.perf_counter()
        s = minimize(lambda f: f @ f, np.tile([1.0, 0, 0], 5), jac=lambda f: 2 * f, method="SLSQP",
                     constraints=[{"type": "eq", "fun": lambda f, G=G, w=w: G @ f + w, "jac": lambda f, G=G: G},
                                  {"type": "ineq", "fun": lambda f: -Ab @ f, "jac": lambda f: -Ab}],
                     options={"ftol": 1e-12, "maxiter": 500})
        st.append(time.perf_counter() - t0)
        if s.success:
            sgap.append(np.linalg.norm(s.x) / exact - 1.0)
    res["slsqp_m8"] = {"median_time_s": float(np.median(st)),
                       "time_ratio_vs_osqp": float(np.median(st) / res["osqp_m8"]["median_time_s"]),
                       "median_gap": float(np.median(sgap)) if sgap else float("nan")}
    full, eps_t, eps_full, tens, warm = [], [], [], [], []
    dx = {f: 0.02 for f in ("thumb", "index", "middle", "ring", "pinky")}
    rng = np.random.default_rng(1)
    for cs, *_rest in probs:
        mass = _rest[-1]
        t0 = time.perf_counter()
        analyse_grasp(cs, np.zeros(3), mass, compute_epsilon=False)
        full.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        r = analyse_grasp(cs, np.zeros(3), mass, compute_epsilon=True)
        eps_full.append(time.perf_counter() - t0)
        eps_t.append(r.timings_s["quality"])
        js = np.array([0.01 * c.normal for c in cs]) + 0.003 * rng.normal(size=(5, 3))
        t0 = time.perf_counter()
        analyse_grasp(cs, np.zeros(3), mass, j_s=js, dx_ds=dx, compute_epsilon=False)
        tens.append(time.perf_counter() - t0)
        # same contact set, new load (the node's case: the object's weight/direction changes)
        t0 = time.perf_counter()
        analyse_grasp(cs, np.zeros(3), mass * 1.1, j_s=js, dx_ds=dx, compute_epsilon=False,
                      gravity_direction=(0.05, 0.0, -1.0))
        warm.append(time.perf_counter() - t0)
    # epsilon alone: the nearest-facet search vs the whole hull (the previous method, and
    # what the volume needs), on the same force-closure wrench sets
    cone = HARD_FINGER.cone(MU, 8)
    lazy_t, whole_t, n_fc = [], [], 0
    for _, G, *_r in probs:
        W = primitive_wrenches(G, cone, G.shape[1] // 3)
        if not force_closure_rank(W)[0]:
            continue
        n_fc += 1
        t0 = time.perf_counter()
        ferrari_canny_epsilon(W, 0.03)
        t1 = time.perf_counter()
        wrench_hull_volume(W, 0.03)  # the whole 6-D hull (its nearest facet is epsilon too)
        t2 = time.perf_counter()
        lazy_t.append(t1 - t0)
        whole_t.append(t2 - t1)
    res["epsilon_nearest_facet_s"] = {"median": float(np.median(lazy_t)), "max": float(np.max(lazy_t)), "n": n_fc}
    res["epsilon_whole_hull_s"] = {"median": float(np.median(whole_t)), "max": float(np.max(whole_t)), "n": n_fc}
    res["analyse_grasp_no_eps_s"] = {"median": float(np.median(full)), "min": float(np.min(full)),
                                     "max": float(np.max(full))}
    res["epsilon_s"] = {"median": float(np.median(eps_t)), "min": float(np.min(eps_t)),
                        "max": float(np.max(eps_t))}
    for key, v in (("analyse_grasp_eps_s", eps_full), ("analyse_grasp_tension_s", tens),
                   ("analyse_grasp_warm_s", warm)):
        res[key] = {"median": float(np.median(v)), "min": float(np.min(v)), "max": float(np.max(v))}
    return res


def main() -> None:
    r = run()
    print(f"{r['n_problems']} feasible random 5-contact problems, mu = {MU}")
    print(f"{'solver':<16}{'median gap':>12}{'max gap':>12}{'feasible':>10}{'median t (us)':>15}")
    for m in (4, 8, 16):
        o = r[f"osqp_m{m}"]
        print(f"{'QP m=' + str(m):<16}{o['median_gap']:>12.4%}{o['max_gap']:>12.4%}{o['feasible']:>10}"
              f"{o['median_time_s'] * 1e6:>15.1f}")
    print(f"{'Clarabel SOCP':<16}{'0 (ref)':>12}{'':>12}{'':>10}{r['clarabel_socp']['median_time_s'] * 1e6:>15.1f}")
    s = r["slsqp_m8"]
    print(f"{'SLSQP m=8':<16}{s['median_gap']:>12.4%}{'':>12}{'':>10}{s['median_time_s'] * 1e6:>15.1f}"
          f"   ({s['time_ratio_vs_osqp']:.1f}x QP)")
    for key, label in (("analyse_grasp_no_eps_s", "analyse_grasp, no epsilon"), ("epsilon_s", "epsilon (in analyse_grasp)"),
                       ("epsilon_nearest_facet_s", "epsilon alone, nearest-facet search"),
                       ("epsilon_whole_hull_s", "epsilon from the whole hull (+ volume)"),
                       ("analyse_grasp_eps_s", "analyse_grasp, with epsilon"),
                       ("analyse_grasp_tension_s", "analyse_grasp + cable tension"),
                       ("analyse_grasp_warm_s", "same contact set, new load (warm update)")):
        v = r[key]
        print(f"{label:<42} median {v['median'] * 1e3:.3f} ms  min {v['min'] * 1e3:.3f}  max {v['max'] * 1e3:.3f}")


if __name__ == "__main__":
    main()
