"""Shared geometry checks for the contact tests (not a test module)."""

from __future__ import annotations

import numpy as np


def inside_convex(mesh, point) -> bool:
    """True when ``point`` is strictly inside the convex triangle mesh (behind every face plane).

    Independent of trimesh's ``contains`` (which needs the optional rtree package).
    """
    tri = np.asarray(mesh.triangles)
    n = np.asarray(mesh.face_normals)
    return bool(np.all(np.einsum("ij,ij->i", n, np.asarray(point, float) - tri[:, 0]) < 0.0))


def l_shape(pose):
    """A non-convex object: an L of two overlapping boxes (a single mesh part), 0.1 kg."""
    import trimesh

    from handgrasp_ros.objects import from_arrays

    a = trimesh.creation.box(extents=[0.04, 0.06, 0.012])
    b = trimesh.creation.box(extents=[0.012, 0.06, 0.04])
    b.apply_translation([-0.014, 0.0, 0.014])
    m = trimesh.util.concatenate([a, b])
    return from_arrays(m.vertices, m.faces, mass=0.1, pose=pose)
