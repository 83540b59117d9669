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
