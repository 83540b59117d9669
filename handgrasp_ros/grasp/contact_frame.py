"""Local contact frame: the orthonormal basis B = [n t1 t2] at a contact.

Convention (DESIGN.md, "The grasp"): ``n`` is the unit INWARD normal (into the
object, the direction in which the finger pushes), palm frame;
``t1 = normalize(n x z)``, with ``y`` in place of ``z`` when ``n`` is within
25 degrees of +-z (where ``n x z`` is short and ill-conditioned);
``t2 = n x t1``. The basis is right-handed: ``det B = n . (t1 x t2) = +1``.
"""

from __future__ import annotations

import numpy as np

from handgrasp_ros.exceptions import GraspInputError

#: Half-angle (rad) of the cone about +-z inside which ``y`` replaces ``z``.
NEAR_Z_ANGLE_RAD: float = np.deg2rad(25.0)
_COS_NEAR_Z: float = float(np.cos(NEAR_Z_ANGLE_RAD))
_Z = np.array([0.0, 0.0, 1.0])
_Y = np.array([0.0, 1.0, 0.0])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b for (k, 3) arrays (np.cross is ~20 us of Python overhead per call)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def contact_bases(normals: np.ndarray) -> np.ndarray:
    """Vectorised :func:`contact_basis` for k normals.

    Args:
        normals: (k, 3) unit inward normals, palm frame.

    Returns:
        (k, 3, 3) array; ``B[i]`` has columns ``n_i, t1_i, t2_i`` (palm frame).
    """
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    near_z = np.abs(n[:, 2]) > _COS_NEAR_Z
    aux = np.where(near_z[:, None], _Y, _Z)
    t1 = cross(n, aux)
    t1 /= np.sqrt(np.einsum("ki,ki->k", t1, t1))[:, None]
    t2 = cross(n, t1)
    return np.stack((n, t1, t2), axis=2)


def contact_basis(n: np.ndarray) -> np.ndarray:
    """Orthonormal right-handed contact basis ``B = [n t1 t2]`` (3 x 3, columns).

    Args:
        n: (3,) unit inward normal, palm frame (normalised here; must be non-zero).

    Returns:
        B (3, 3): column 0 is ``n``, column 1 ``t1 = normalize(n x z)`` (or
        ``normalize(n x y)`` when ``|n . z| > cos 25 deg``), column 2 ``t2 = n x t1``.
    """
    v = np.asarray(n, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise GraspInputError(f"contact normal must be a finite 3-vector, got {v!r}")
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise GraspInputError("contact normal has zero length")
    return contact_bases((v / norm)[None, :])[0]
