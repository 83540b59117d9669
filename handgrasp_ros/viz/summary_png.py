"""A one-picture summary of a demo run (matplotlib, no viewer needed).

Top: each object with the hand stopped on it, the contacts and the contact forces
(arrows, from the core analysis of the same grasp); for a planned object also the centre of
every candidate pose the planner kept, coloured by its cable tension (the best one ringed). Bottom: the cable tension the
wearer must pull against the fold, as the suite's grasp_node reported it while closing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

FORCE_SCALE_M_PER_N = 0.004


def write_summary(path: Path, runs: Sequence[Any], cfg: dict) -> dict[str, int]:
    """Write the PNG for demo ``runs`` (objects with their specs, tension curves and, for planned
    objects, ``run.plan["candidates"]``); returns the candidates drawn per object name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from handgrasp_ros.evaluation import evaluate_grasp
    from handgrasp_ros.kinematics import HandKinematics
    from handgrasp_ros.objects import load_object
    from handgrasp_ros.settings import GraspSettings

    kin = HandKinematics()
    settings = GraspSettings(gravity_direction=tuple(cfg["gravity_direction"]), mu=float(cfg["mu"]),
                             wearer_max_cable_force_N=float(cfg["wearer_max_cable_force_N"]),
                             fatigue_free_fraction=float(cfg["fatigue_free_fraction"]))
    drawn: dict[str, int] = {}
    n = len(runs)
    cols = min(n, 4)
    rows = math.ceil(n / cols)
    fig = plt.figure(figsize=(4.2 * cols, 4.0 * rows + 3.6))
    grid = fig.add_gridspec(rows + 1, cols, height_ratios=[4.0] * rows + [3.2])
    for i, run in enumerate(runs):
        ax = fig.add_subplot(grid[i // cols, i % cols], projection="3d")
        obj = load_object(run.spec)
        ev = evaluate_grasp(kin, obj, settings)
        mesh = obj.display_mesh.copy()
        mesh.apply_transform(obj.pose)
        ax.add_collection3d(Poly3DCollection(mesh.triangles, alpha=0.25, facecolor="tab:blue", edgecolor="none"))
        poses = kin.link_poses(ev.angles)
        for f in kin.config.fingers:
            for link, L, r in zip(f.link_names, f.link_lengths, f.link_radii):
                T = poses[link]
                a, b = T[:3, 3], T[:3, 3] + L * T[:3, 0]
                ax.plot(*zip(a, b), color="0.35", linewidth=500 * r, solid_capstyle="round")
        for c, cf in zip(ev.result.contacts, ev.result.forces):
            p = np.asarray(c.point)
            f = np.asarray(cf.force_N) * FORCE_SCALE_M_PER_N
            ax.scatter(*p, color="gold", s=18, depthshade=False)
            ax.quiver(*(p - f), *f, color="tab:red", linewidth=1.5, arrow_length_ratio=0.25)
        candidates = (getattr(run, "plan", None) or {}).get("candidates") or []
        if candidates:
            # each candidate's object origin (its pose's translation), coloured by tension, N
            c_pts = np.array([np.asarray(c["pose"], dtype=float)[:3, 3] for c in candidates])
            c_t = np.array([float(c["tension_N"]) if c["tension_N"] is not None else np.nan for c in candidates])
            ax.scatter(*c_pts.T, c=np.nan_to_num(c_t, nan=np.nanmax(c_t) if np.isfinite(c_t).any() else 0.0),
                       cmap="viridis", s=10, depthshade=False)
            ax.scatter(*c_pts[0], s=60, facecolors="none", edgecolors="k", depthshade=False)
            drawn[run.name] = len(candidates)
        _equal_axes(ax, np.vstack([mesh.vertices, np.array([T[:3, 3] for T in poses.values()])]))
        r = ev.result
        t = r.tension.total_N if r.tension is not None and r.tension.feasible else float("nan")
        ax.set_title(f"{run.name}: {'holds' if r.holds else 'does not hold'}"
                     f"{', closure' if r.force_closure else ''}\n{obj.mass:.3f} kg, cable {t:.1f} N", fontsize=9)
        ax.view_init(elev=12, azim=-60)
        ax.set_xlabel("x m", fontsize=7)
        ax.set_ylabel("y m", fontsize=7)
        ax.set_zlabel("z m", fontsize=7)
        ax.tick_params(labelsize=6)
    ax = fig.add_subplot(grid[rows, :])
    limit = cfg["wearer_max_cable_force_N"] * cfg["fatigue_free_fraction"]
    for run in runs:
        if run.curve:
            s, t = zip(*sorted(run.curve))
            ax.plot(s, t, label=run.name, linewidth=1.5)
    ax.axhline(limit, color="k", linestyle="--", linewidth=1, label=f"fatigue-free limit {limit:.0f} N")
    ax.set_xlabel("commanded fold s (wrist flexion)")
    ax.set_ylabel("total cable tension N (least)")
    ax.set_title("Cable tension the wearer must pull to hold each object, as the fingers close")
    ax.set_xlim(0, 1)
    ax.legend(fontsize=8, ncol=4)
    ax.grid(alpha=0.3)
    fig.suptitle(f"handgrasp_ros demo: gravity {list(cfg['gravity_direction'])} in the palm frame, mu = {cfg['mu']}")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return drawn


def _equal_axes(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, r = (lo + hi) / 2, (hi - lo).max() / 2 + 0.005
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
