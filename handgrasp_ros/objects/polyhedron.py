"""Seeded random convex polyhedra, like Hwang 2025's objects.

Hwang 2025 drew Wolfram ``RandomPolyhedron[]`` shapes, then scaled and translated them. Here:
``n_points`` points are drawn from ``numpy.random.default_rng(seed)`` uniformly in
``[-1, 1]^3``, multiplied per axis by ``scale`` (m), and their convex hull (qhull) is the
object. The **object frame is centred on the hull's centre of mass** (vertices are shifted by
it), and ``offset`` (m, palm frame) **goes into the pose**: the returned pose is ``pose`` with
``offset`` added to its translation, so with the default identity pose the centre of mass sits
at ``offset`` in the palm frame. (Hwang 2025 translated the vertices instead; its centre of
mass was therefore at ``offset`` + the hull centroid of the raw points.)

The same seed and arguments give identical vertices on every machine (numpy's PCG64 stream).
A degenerate draw (coplanar points, a hull with fewer than 4 vertices) is redrawn from the
same generator, so the result stays deterministic.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

from handgrasp_ros.exceptions import ObjectError
from handgrasp_ros.objects.body import DEFAULT_DENSITY, GraspObject, check_pose, check_positive

#: Draws tried before giving up on a degenerate configuration.
MAX_DRAWS = 100


def _vector3(value: float | Sequence[float], what: str) -> np.ndarray:
    """A scalar or 3 numbers as a float (3,) array."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ObjectError(f"{what} must be a number or 3 numbers, got {value!r}") from None
    if arr.ndim == 0:
        arr = np.repeat(arr, 3)
    if arr.shape != (3,):
        raise ObjectError(f"{what} must be a number or 3 numbers, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ObjectError(f"{what} must be finite, got {arr.tolist()}")
    return arr


def random_hull(seed: int, n_points: int = 12, scale: float | Sequence[float] = (0.03, 0.02, 0.02)) -> trimesh.Trimesh:
    """The convex hull (object frame, m, centred on its centre of mass) of a seeded draw."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ObjectError(f"polyhedron seed must be an integer, got {type(seed).__name__} {seed!r}")
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 4:
        raise ObjectError(f"polyhedron n_points must be an integer >= 4, got {n_points!r}")
    if int(seed) < 0:
        raise ObjectError(f"polyhedron seed must be >= 0, got {seed}")
    s = _vector3(scale, "polyhedron scale (m)")
    for axis, v in zip("xyz", s):
        check_positive(float(v), f"polyhedron scale {axis} (m)")
    rng = np.random.default_rng(int(seed))
    for _ in range(MAX_DRAWS):
        points = rng.uniform(-1.0, 1.0, size=(int(n_points), 3)) * s
        try:
            hull = trimesh.convex.convex_hull(points)
        except Exception:  # qhull rejects coplanar / degenerate input
            continue
        if (
            len(hull.vertices) >= 4
            and hull.is_watertight
            and hull.volume > 1e-9 * float(np.prod(s))
        ):
            hull.apply_translation(-hull.center_mass)
            return hull
    raise ObjectError(
        f"polyhedron seed={seed} n_points={n_points}: no non-degenerate hull in {MAX_DRAWS} draws"
    )


def random_polyhedron(
    seed: int,
    n_points: int = 12,
    scale: float | Sequence[float] = (0.03, 0.02, 0.02),
    offset: Sequence[float] = (0.0, 0.0, 0.0),
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
    pose: np.ndarray | None = None,
    name: str | None = None,
) -> GraspObject:
    """A seeded random convex polyhedron (see the module docstring for frames).

    ``scale``: half-extent of the sampling box per axis, m (one number for all three).
    ``offset``: m, palm frame, added to the translation of ``pose`` (identity when ``None``).
    Mass: ``mass`` (kg) when given, else ``density`` (kg/m^3) x hull volume.
    """
    hull = random_hull(seed, n_points, scale)
    T = check_pose(pose, "polyhedron pose").copy()
    T[:3, 3] += _vector3(offset, "polyhedron offset (m)")
    label = name or f"polyhedron_{int(seed)}"
    return GraspObject.from_parts(
        label, [hull], mass=mass, density=density, pose=T, kind="polyhedron", source=label,
        params={"seed": int(seed), "n_points": int(n_points)},
    )
