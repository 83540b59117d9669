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
from handgrasp_ros.grasp.contact_frame import contact_bases
from handgrasp_ros.grasp.contact_model import ContactModel, contact_blocks, get_model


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
    blocks = contact_blocks(mdl, contact_bases(n), p - c)
    return grasp_map_from_blocks(blocks)


def grasp_map_from_blocks(blocks: np.ndarray) -> np.ndarray:
    """Concatenate (k, 6, d) contact blocks into G (6, d k)."""
    k, _, d = blocks.shape
    return blocks.transpose(1, 0, 2).reshape(6, k * d)
