"""Primitive objects: box, sphere, cylinder, capsule.

Each keeps its defining dimensions in ``params`` and carries a watertight triangle mesh in its
own object frame, centred on the origin (the centre of mass), built with
:mod:`trimesh.creation`, for display. Dimensions are metres; cylinders and capsules have their
axis along the object's z. The contact queries use the analytic solid (sphere, capsule,
cylinder; see :func:`handgrasp_ros.contacts.contact_query.analytic_shape`; a box's mesh is its
exact polyhedron), not the tessellation (cylinder 64 sections: volume -0.16%; sphere icosphere
subdivisions 4: -0.22%, faces up to 4.5e-5 m inside at r = 0.03 m; capsule 64 x 64: -0.2%).

Mass is ``mass`` (kg) when given (not ``None`` and not 0), else ``density`` (kg/m^3) times the
closed-form volume (:func:`handgrasp_ros.objects.body.primitive_volume`), so mass and the
solid the contacts see agree. ``pose`` is ``T_palm_object`` (4x4),
identity when ``None``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

from handgrasp_ros.exceptions import ObjectError
from handgrasp_ros.objects.body import DEFAULT_DENSITY, GraspObject, check_positive

CYLINDER_SECTIONS = 64
SPHERE_SUBDIVISIONS = 4
CAPSULE_COUNT = (64, 64)


def box(
    size_xyz: Sequence[float],
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
    pose: np.ndarray | None = None,
    name: str = "box",
) -> GraspObject:
    """A box of edge lengths ``size_xyz`` = (x, y, z), m, centred on the object origin."""
    try:
        size = [float(v) for v in size_xyz]
    except (TypeError, ValueError):
        raise ObjectError(f"box size must be 3 numbers [x, y, z] in m, got {size_xyz!r}") from None
    if len(size) != 3:
        raise ObjectError(f"box size must be 3 numbers [x, y, z] in m, got {len(size)}")
    for axis, v in zip("xyz", size):
        check_positive(v, f"box size {axis} (m)")
    mesh = trimesh.creation.box(extents=size)
    return GraspObject.from_parts(
        name, [mesh], mass=mass, density=density, pose=pose, kind="box",
        source=name, params={"size": size},
    )


def sphere(
    radius: float,
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
    pose: np.ndarray | None = None,
    name: str = "sphere",
) -> GraspObject:
    """A sphere of ``radius`` (m) centred on the object origin (icosphere, vertices on it)."""
    r = check_positive(radius, "sphere radius (m)")
    mesh = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=r)
    return GraspObject.from_parts(
        name, [mesh], mass=mass, density=density, pose=pose, kind="sphere",
        source=name, params={"radius": r},
    )


def cylinder(
    radius: float,
    length: float,
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
    pose: np.ndarray | None = None,
    name: str = "cylinder",
) -> GraspObject:
    """A closed cylinder (a cup, a can) of ``radius`` and ``length`` (m), axis along the
    object's z, spanning z in [-length/2, length/2]."""
    r = check_positive(radius, "cylinder radius (m)")
    h = check_positive(length, "cylinder length (m)")
    mesh = trimesh.creation.cylinder(radius=r, height=h, sections=CYLINDER_SECTIONS)
    return GraspObject.from_parts(
        name, [mesh], mass=mass, density=density, pose=pose, kind="cylinder",
        source=name, params={"radius": r, "length": h},
    )


def capsule(
    radius: float,
    length: float,
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
    pose: np.ndarray | None = None,
    name: str = "capsule",
) -> GraspObject:
    """A capsule along the object's z: a cylinder of ``radius`` and ``length`` (m) capped by
    two hemispheres. ``length`` is the cylindrical part only (the distance between the
    hemisphere centres, SDF convention); the total length is ``length + 2 radius``.
    ``length`` may be 0 (a sphere)."""
    r = check_positive(radius, "capsule radius (m)")
    if isinstance(length, (int, float)) and not isinstance(length, bool) and float(length) == 0.0:
        h = 0.0
    else:
        h = check_positive(length, "capsule length (m)")
    mesh = trimesh.creation.capsule(height=h, radius=r, count=list(CAPSULE_COUNT))
    return GraspObject.from_parts(
        name, [mesh], mass=mass, density=density, pose=pose, kind="capsule",
        source=name, params={"radius": r, "length": h},
    )
