"""The grasp map G: contact forces (local coordinates) to the object wrench.

    w = G f,   G = [G_1 ... G_k],   G_i = [B_i; r_i x B_i],   r_i = p_i - reference

(Murray, Li & Sastry 1994, eq. 5.14). Wrench convention: ``w = [force; torque]``
applied TO the object BY the contacts, palm frame, torque about ``reference``
(the object centroid), N and N m. Shapes: 6 x k (frictionless), 6 x 3k (hard
finger), 6 x 4k (soft finger; 4th column of each block is ``[0; n_i]``).
"""

from __future__ import annotations

import numpy as np

from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.grasp.contact_frame import _COS_NEAR_Z
from handgrasp_ros.grasp.contact_model import ContactModel, get_model


def grasp_map(
    points: np.ndarray,
    normals: np.ndarray,
    reference: np.ndarray,
    model: str | ContactModel = "hard_finger",
) -> np.ndarray:
    """Grasp map G (6 x d k).

    Args:
        points: (k, 3) contact points, palm frame, m.
        normals: (k, 3) unit inward normals, palm frame.
        reference: (3,) point about which torques are taken (object centroid), palm frame, m.
        model: contact model name or :class:`ContactModel`.

    Returns:
        G (6, d k); columns of contact i are ``[i d, (i+1) d)``.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    c = np.asarray(reference, dtype=float).reshape(3)
    if p.shape != n.shape:
        raise GraspInputError(f"points {p.shape} and normals {n.shape} differ in shape")
    mdl = get_model(model)
    return grasp_map_and_bases(n, p - c, mdl.dim)[0]


def grasp_map_and_bases(normals: np.ndarray, r: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray]:
    """G (6, d k) and the contact bases B (k, 3, 3) in one vectorised pass.

    Same numbers as ``contact_blocks(model, contact_bases(normals), r)`` (the same
    formulas on the same floats, written straight into G: ``n x z = (n_y, -n_x, 0)``,
    ``n x y = (-n_z, 0, n_x)``), without the per-call overhead of the generic helpers.

    Args:
        normals: (k, 3) unit inward normals, palm frame.
        r: (k, 3) contact points minus the reference point, palm frame, m.
        d: local force dimension of the contact model (1, 3 or 4).

    Returns:
        ``(G, B)``; B is a read-only view into the hard-finger map (columns n, t1, t2).
    """
    k = normals.shape[0]
    H = np.empty((6, k, 3))  # hard-finger blocks, [xyz-row, contact, column]
    nT = normals.T
    nx, ny, nz = nT[0], nT[1], nT[2]
    H[0:3, :, 0] = nT
    near = np.abs(nz) > _COS_NEAR_Z
    if near.any():
        a = np.where(near, -nz, ny)
        b = np.where(near, 0.0, -nx)
        c = np.where(near, nx, 0.0)
    else:
        a, b, c = ny, -nx, np.zeros(k)
    s = np.sqrt(a * a + b * b + c * c)
    a = a / s
    b = b / s
    c = c / s
    H[0, :, 1] = a
    H[1, :, 1] = b
    H[2, :, 1] = c
    H[0, :, 2] = ny * c - nz * b
    H[1, :, 2] = nz * a - nx * c
    H[2, :, 2] = nx * b - ny * a
    rT = r.T
    rx, ry, rz = rT[0, :, None], rT[1, :, None], rT[2, :, None]
    bx, by, bz = H[0], H[1], H[2]
    H[3] = ry * bz - rz * by
    H[4] = rz * bx - rx * bz
    H[5] = rx * by - ry * bx
    B = H[:3].transpose(1, 0, 2)
    if d == 3:
        G = H.reshape(6, 3 * k)
    elif d == 1:
        G = np.ascontiguousarray(H[:, :, 0])
    else:
        G4 = np.zeros((6, k, d))
        G4[:, :, :3] = H
        G4[3:, :, 3] = nT
        G = G4.reshape(6, d * k)
    B.flags.writeable = False
    return G, B


def grasp_map_from_blocks(blocks: np.ndarray) -> np.ndarray:
    """Concatenate (k, 6, d) contact blocks into G (6, d k)."""
    k, _, d = blocks.shape
    return blocks.transpose(1, 0, 2).reshape(6, k * d)
