"""Shared builders for the grasp tests (not a test module)."""

from __future__ import annotations

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.settings import GraspSettings

FINGERS = ("thumb", "index", "middle", "ring", "pinky")
#: The settings the analysis tests were written for: the defaults, palm down (gravity -z; the
#: suite's default is thumb up, -y).
PALM_DOWN = GraspSettings(gravity_direction=(0.0, 0.0, -1.0))


def random_contacts(k: int, rng: np.random.Generator, radius: float = 0.03, spread: float = 0.3):
    """k contacts on a sphere of ``radius`` about the origin, normals inward-ish."""
    p = rng.normal(size=(k, 3))
    p *= radius / np.linalg.norm(p, axis=1)[:, None]
    n = -p / radius + spread * rng.normal(size=(k, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    return [Contact(point=p[i], normal=n[i], finger=FINGERS[i % 5], link=f"{FINGERS[i % 5]}_distal")
            for i in range(k)]


def contact(point, normal, finger="index", link=None):
    n = np.asarray(normal, float)
    return Contact(point=np.asarray(point, float), normal=n / np.linalg.norm(n), finger=finger,
                   link=link or f"{finger}_distal")


def equator_contacts(radius=0.03, z=0.0):
    """Three contacts at 120 degrees on a sphere's equator, normals to the centre."""
    out = []
    for i, f in enumerate(("thumb", "index", "middle")):
        a = 2 * np.pi * i / 3
        p = radius * np.array([np.cos(a), np.sin(a), z])
        out.append(contact(p, -p, f))
    return out


def break_solvers(monkeypatch, module, broken) -> None:
    """Make the force QPs' solvers named in ``broken`` fail where ``module`` (equilibrium or
    cable_tension) calls them, to reach the fallbacks after them: ``nnls`` returns "solved" with
    forces that do not balance the load (its verification must reject them), ``osqp`` runs out
    of iterations."""
    from handgrasp_ros.grasp.ldp import ExactSolution
    from handgrasp_ros.grasp.qp_cache import QPSolution

    if "nnls" in broken:
        monkeypatch.setattr(module, "solve_qp",
                            lambda G, b, H, *a, **kw: ExactSolution(np.zeros(G.shape[1]), "solved", 0, 0.0))
    if "osqp" in broken:
        monkeypatch.setattr(module, "solve_osqp",
                            lambda P, q, A, l, u: QPSolution(np.full(len(q), np.nan), "maximum iterations reached", 0, 0.0))


def three_verdicts():
    """Three analysed grasps of the equator contacts, palm down: one that holds, one over a 0.5 N
    cable limit (``tension_over_limit``) and a single contact that cannot hold."""
    from handgrasp_ros.grasp import analyse_grasp

    js = np.array([0.01 * c.normal for c in equator_contacts()])
    dx = {"thumb": 0.02, "index": 0.02, "middle": 0.02}
    held = analyse_grasp(equator_contacts(), np.zeros(3), 0.3, PALM_DOWN, j_s=js, dx_ds=dx)
    over = analyse_grasp(equator_contacts(), np.zeros(3), 0.3, PALM_DOWN, j_s=js, dx_ds=dx,
                         wearer_max_cable_force_N=0.5)
    falls = analyse_grasp([contact([0.02, 0, 0], [-1, 0, 0])], np.zeros(3), 0.1, PALM_DOWN)
    return held, over, falls
