"""Contact models: which wrenches a contact can transmit and their friction cones (``friction_cone``).

Local coordinates of one contact's force ``f_i`` (d components):

* ``frictionless`` (d = 1): ``f_n``; wrench basis ``[n; r x n]``; cone ``f_n >= 0``.
* ``hard_finger`` (d = 3, Hwang 2025's, default): ``(f_n, f_t1, f_t2)``; wrench basis
  ``[B; r x B]``; cone: the inscribed m-facet pyramid of ``|f_t| <= mu f_n``.
* ``soft_finger`` (d = 4): ``(f_n, f_t1, f_t2, m_n)`` with ``m_n`` the torsional
  moment about n (N m); wrench basis ``[B 0; r x B n]``; cone: the hard-finger
  pyramid AND ``|m_n| <= gamma f_n`` (Murray, Li & Sastry 1994, sec. 5.2, the
  decoupled soft-finger model), ``gamma`` the torsional coefficient in METRES
  (default 0.005 m, about mu x a 1 cm contact patch radius).

The cones themselves (the pyramid's rows and edges, the exact cone's rows, the checks)
are in ``friction_cone``; :meth:`ContactModel.cone` and :meth:`ContactModel.exact_cone`
give a model's.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.grasp.friction_cone import ExactCone, PyramidCone

#: Default torsional friction coefficient of the soft-finger model, m.
DEFAULT_TORSION_GAMMA_M: float = 0.005


@dataclass(frozen=True)
class ContactModel:
    """A point-contact model.

    Attributes:
        name: ``frictionless``, ``hard_finger`` or ``soft_finger``.
        dim: number d of local force components per contact (1, 3, 4).
        min_contacts: fewest contacts with which a grasp of this model can be force
            closure (frictionless 7, hard finger 3, soft finger 2).
        gamma: torsional coefficient, m (soft finger only).
    """

    name: str
    dim: int
    min_contacts: int
    gamma: float = 0.0

    def wrench_basis(self, B: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Per-contact block ``G_i`` (6 x d): ``[B; r x B]`` restricted to the model.

        Args:
            B: (3, 3) contact basis ``[n t1 t2]``, palm frame.
            r: (3,) contact point minus reference point, palm frame, m.
        """
        return contact_blocks(self, B[None], np.asarray(r, float)[None])[0]

    def cone(self, mu: float, m: int = 8) -> PyramidCone:
        """The inscribed m-facet pyramid of this model for friction coefficient ``mu``.

        Cached per (model, mu, m): the arrays are shared and read-only.
        """
        if not (isinstance(mu, (int, float)) and isinstance(m, int)):
            return PyramidCone.of(self.dim, mu, m, self.gamma)
        return _cached_cone(self, float(mu), m)

    def exact_cone(self, mu: float) -> ExactCone:
        """The exact Coulomb cone of this model for friction coefficient ``mu``."""
        return ExactCone(self.dim, float(mu), float(self.gamma))


@lru_cache(maxsize=256)
def _cached_cone(model: ContactModel, mu: float, m: int) -> PyramidCone:
    cone = PyramidCone.of(model.dim, mu, m, model.gamma)
    cone.A.setflags(write=False)
    cone.edges.setflags(write=False)
    return cone


FRICTIONLESS = ContactModel("frictionless", 1, 7)
HARD_FINGER = ContactModel("hard_finger", 3, 3)
SOFT_FINGER = ContactModel("soft_finger", 4, 2, DEFAULT_TORSION_GAMMA_M)


def get_model(model: str | ContactModel = "hard_finger", gamma: float | None = None) -> ContactModel:
    """Resolve a model name (or pass a :class:`ContactModel` through).

    Args:
        model: ``frictionless``, ``hard_finger`` or ``soft_finger``.
        gamma: soft-finger torsional coefficient, m (default 0.005 m).
    """
    if isinstance(model, ContactModel):
        return model
    if model == "frictionless":
        return FRICTIONLESS
    if model == "hard_finger":
        return HARD_FINGER
    if model == "soft_finger":
        if gamma is None:
            return SOFT_FINGER
        if not np.isfinite(gamma) or gamma < 0:
            raise GraspInputError(f"soft-finger torsional coefficient gamma must be >= 0 m, got {gamma}")
        return ContactModel("soft_finger", 4, 2, float(gamma))
    raise GraspInputError(
        f"unknown contact model {model!r}; use 'frictionless', 'hard_finger' or 'soft_finger'"
    )


def contact_blocks(model: ContactModel, B: np.ndarray, r: np.ndarray) -> np.ndarray:
    """All contact blocks at once: (k, 6, d) with ``G_i = [B_i; r_i x B_i]`` (+ ``[0; n_i]`` soft).

    Args:
        B: (k, 3, 3) contact bases, palm frame.
        r: (k, 3) contact points minus the reference point, palm frame, m.
    """
    k = B.shape[0]
    d = model.dim
    blocks = np.zeros((k, 6, d))
    cols = min(d, 3)
    Bc = B[:, :, :cols]
    blocks[:, :3, :cols] = Bc
    # r x b for every column b of B: cross along axis 1 (the xyz axis).
    rx, ry, rz = r[:, 0, None], r[:, 1, None], r[:, 2, None]
    bx, by, bz = Bc[:, 0], Bc[:, 1], Bc[:, 2]
    blocks[:, 3, :cols] = ry * bz - rz * by
    blocks[:, 4, :cols] = rz * bx - rx * bz
    blocks[:, 5, :cols] = rx * by - ry * bx
    if d == 4:
        blocks[:, 3:, 3] = B[:, :, 0]
    return blocks
