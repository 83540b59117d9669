"""The friction cone of a contact, once: the exact Coulomb cone and its inscribed m-facet pyramid.

The true (exact) cone, in local contact coordinates ``f = (f_n, f_t1, f_t2[, m_n])``:

    sqrt(f_t1^2 + f_t2^2) <= mu f_n,   f_n >= 0,   (soft finger)  |m_n| <= gamma f_n

(Coulomb's law, e.g. Prattichizzo & Trinkle, Springer Handbook of Robotics, ch. 28, eq. 28.8;
the soft-finger torsion bound of Murray, Li & Sastry 1994, sec. 5.2, decoupled as in
``contact_model``). The inscribed pyramid has its m edges ON the true cone, at azimuths
``theta_j = 2 pi j / m``:

    e_j = (1, mu cos theta_j, mu sin theta_j),            j = 0 .. m-1

and its m facets half-way between, at azimuths ``phi_k = (2k + 1) pi / m``, at the
apothem ``mu cos(pi/m)`` from the axis:

    cos(phi_k) f_t1 + sin(phi_k) f_t2 - mu cos(pi/m) f_n <= 0,   i.e.  A f <= 0.

Every f with ``A f <= 0`` is a non-negative combination of the edges, hence inside
the true cone (the pyramid is inscribed). The pyramid contains the circular cone
of coefficient ``mu cos(pi/m)``, so: cone(mu cos(pi/m)) <= pyramid <= cone(mu). A "holds"
or "within the limit" on the pyramid therefore stays true on the exact cone, while a
"cannot hold" or "over the limit" can be an artefact of the linearisation
(``analysis.confirm_on_exact``).

One class per cone: :class:`PyramidCone` (rows ``A`` for the QPs, edges for force closure
and for drawing) and :class:`ExactCone` (the second-order cone rows for Clarabel). Both
give the check a solver's answer must pass (:meth:`violation`, :attr:`tol_rel`) and their
name (``pyramid`` / ``exact``, the ``cone`` of an ``EquilibriumResult``). The Rerun log
and the RViz markers draw the pyramid's edges (:func:`drawn_edge_ends`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

import numpy as np

from handgrasp_ros.exceptions import GraspInputError

#: Largest pyramid-row violation accepted, relative to the largest force component.
CONE_TOL_REL: float = 1e-8
#: Largest violation of an exact-cone row accepted, relative to the largest force component
#: (Clarabel's interior-point accuracy, the answers are verified in numpy).
EXACT_CONE_TOL_REL: float = 1e-7


def _check(mu: float, m: int) -> None:
    if not np.isfinite(mu) or mu < 0.0:
        raise GraspInputError(f"friction coefficient mu must be finite and >= 0, got {mu}")
    if int(m) != m or m < 3:
        raise GraspInputError(f"cone_facets must be an integer >= 3, got {m}")


def pyramid_facets(mu: float, m: int = 8) -> np.ndarray:
    """Facet inequalities of the inscribed pyramid, ``A f <= 0``.

    Args:
        mu: Coulomb friction coefficient (dimensionless, >= 0).
        m: number of facets (>= 3).

    Returns:
        A (m, 3) acting on local coordinates ``(f_n, f_t1, f_t2)``; row k is
        ``(-mu cos(pi/m), cos phi_k, sin phi_k)`` with ``phi_k = (2k+1) pi / m``.
    """
    _check(mu, m)
    phi = (2.0 * np.arange(m) + 1.0) * np.pi / m
    apothem = mu * np.cos(np.pi / m)
    return np.column_stack((np.full(m, -apothem), np.cos(phi), np.sin(phi)))


def pyramid_edges(mu: float, m: int = 8) -> np.ndarray:
    """Edge (primitive force) directions of the inscribed pyramid.

    Args:
        mu: Coulomb friction coefficient (>= 0).
        m: number of edges = facets (>= 3).

    Returns:
        E (3, m); column j is ``(1, mu cos theta_j, mu sin theta_j)``,
        ``theta_j = 2 pi j / m``: unit normal component, on the true cone.
    """
    _check(mu, m)
    theta = 2.0 * np.pi * np.arange(m) / m
    return np.vstack((np.ones(m), mu * np.cos(theta), mu * np.sin(theta)))


@dataclass(frozen=True)
class PyramidCone:
    """The linearised cone of one contact model in local coordinates (d components).

    Attributes:
        A: (rows, d) inequalities ``A f_i <= 0`` (the last row is ``-f_n <= 0``).
        edges: (d, E) primitive force directions (unit normal component); the cone
            is their non-negative span.
    """

    A: np.ndarray
    edges: np.ndarray
    name: ClassVar[str] = "pyramid"
    tol_rel: ClassVar[float] = CONE_TOL_REL
    violated: ClassVar[str] = "a cone constraint is violated by"

    @property
    def dim(self) -> int:
        """Local force components d per contact."""
        return int(self.A.shape[1])

    @classmethod
    def of(cls, dim: int, mu: float, m: int = 8, gamma: float = 0.0) -> PyramidCone:
        """The pyramid of a contact model with ``dim`` components (1 frictionless: ``f_n >= 0``;
        3 hard finger; 4 soft finger: the hard-finger pyramid and ``|m_n| <= gamma f_n``, gamma in m).

        Every model carries ``f_n >= 0`` explicitly (redundant with the pyramid for m >= 3, but it
        makes the frictionless and mu = 0 cases the same code path)."""
        if dim == 1:
            return cls(A=np.array([[-1.0]]), edges=np.array([[1.0]]))
        facets = pyramid_facets(mu, m)
        edges = pyramid_edges(mu, m)
        normal_row = np.array([[-1.0, 0.0, 0.0]])
        if dim == 3:
            return cls(A=np.vstack((facets, normal_row)), edges=edges)
        g = gamma
        A = np.vstack(
            (
                np.column_stack((facets, np.zeros(m))),
                [[-g, 0.0, 0.0, 1.0], [-g, 0.0, 0.0, -1.0], [-1.0, 0.0, 0.0, 0.0]],
            )
        )
        E = np.hstack((np.vstack((edges, np.full(m, g))), np.vstack((edges, np.full(m, -g)))))
        return cls(A=A, edges=E)

    def violation(self, f_local: np.ndarray) -> float:
        """Largest ``A f_c`` over the contacts' local forces ``f_local`` (k, d), N."""
        return float((f_local @ self.A.T).max())


@dataclass(frozen=True)
class ExactCone:
    """The exact Coulomb cone of one contact model (module doc) in local coordinates.

    Attributes:
        dim: local force components d per contact (1, 3, 4).
        mu: friction coefficient; gamma: soft-finger torsional coefficient, m (d = 4).
    """

    dim: int
    mu: float
    gamma: float = 0.0
    name: ClassVar[str] = "exact"
    tol_rel: ClassVar[float] = EXACT_CONE_TOL_REL
    violated: ClassVar[str] = "the friction cone is violated by"

    def violation(self, f_local: np.ndarray) -> float:
        """Largest violation (N / N m) of the exact cone rows by forces ``f_local`` (k, d)."""
        return exact_cone_violation(f_local, self.mu, self.gamma)

    def conic_rows(self, k: int):
        """Rows (A_K, b_K = 0) and Clarabel cones of the k contacts' constraints ``s = -A_K x in K``
        (COO lists rows, cols, vals; the row count; the cones), block by block (linear in k)."""
        import clarabel

        d, mu, gamma = self.dim, float(self.mu), float(self.gamma)
        rows, cols, vals, cones = [], [], [], []
        r = 0

        def add(entries, n_rows, cone):
            nonlocal r
            for i, j, v in entries:
                rows.append(r + i)
                cols.append(j)
                vals.append(v)
            r += n_rows
            cones.append(cone)

        for c in range(k):
            o = c * d
            lin = [(0, o, -1.0)]  # f_n >= 0
            n_lin = 1
            if d == 4:  # gamma f_n - m_n >= 0, gamma f_n + m_n >= 0
                lin += [(1, o, -gamma), (1, o + 3, 1.0), (2, o, -gamma), (2, o + 3, -1.0)]
                n_lin = 3
            add(lin, n_lin, clarabel.NonnegativeConeT(n_lin))
            if d >= 3:
                if mu > 0.0:  # (mu f_n, f_t1, f_t2) in the second-order cone
                    add([(0, o, -mu), (1, o + 1, -1.0), (2, o + 2, -1.0)], 3, clarabel.SecondOrderConeT(3))
                else:  # mu = 0: no friction at all (an SOC with an empty interior would stall the solver)
                    add([(0, o + 1, 1.0), (1, o + 2, 1.0)], 2, clarabel.ZeroConeT(2))
        return rows, cols, vals, r, cones


def pyramid_conic_rows(cone: PyramidCone, k: int):
    """:meth:`ExactCone.conic_rows` for the pyramid: k blocks of ``A`` in Clarabel's nonnegative cone."""
    import clarabel

    Ac = np.asarray(cone.A, dtype=float)
    nz = np.nonzero(Ac)
    rows, cols, vals, cones = [], [], [], []
    n_rows, d = Ac.shape
    for c in range(k):
        for i, j in zip(*nz):
            rows.append(c * n_rows + int(i))
            cols.append(c * d + int(j))
            vals.append(float(Ac[i, j]))
        cones.append(clarabel.NonnegativeConeT(n_rows))
    return rows, cols, vals, k * n_rows, cones


def exact_cone_violation(f_local: np.ndarray, mu: float, gamma: float | None) -> float:
    """Largest violation (N / N m) of the exact cone rows by forces ``f_local`` (k, d)."""
    fl = np.asarray(f_local, dtype=float)
    d = fl.shape[1]
    v = -fl[:, 0]
    if d >= 3:
        v = np.maximum(v, np.hypot(fl[:, 1], fl[:, 2]) - mu * fl[:, 0])
    if d == 4:
        v = np.maximum(v, np.abs(fl[:, 3]) - float(gamma) * fl[:, 0])
    return float(v.max()) if v.size else 0.0


@lru_cache(maxsize=64)
def _unit_edges(mu: float, m: int) -> np.ndarray:
    E = pyramid_edges(mu, m)
    E = E / np.linalg.norm(E, axis=0)
    E.setflags(write=False)
    return E


def drawn_edge_ends(points: np.ndarray, bases: np.ndarray, mu: float, m: int, length_m: float, *,
                    slant: bool = True) -> np.ndarray:
    """Far ends of the pyramid's m edges drawn at each contact, palm frame, m: (k, m, 3).

    The edge j of contact i is drawn from the contact point ``p_i`` to ``p_i - length_m B_i e_j``
    (``e_j`` of :func:`pyramid_edges`, made unit with ``slant``; else the axial height is
    ``length_m``): the cone opens away from the object, on the side of the force arrows, which
    end at the contact point, so a force the pyramid admits has its tail inside the drawing.

    Args:
        points: (k, 3) contact points; bases: (k, 3, 3) contact bases ``[n t1 t2]`` (palm frame).
        mu: friction coefficient; m: the configured facets (>= 3).
    """
    E = _unit_edges(float(mu), int(m)) if slant else pyramid_edges(mu, m)
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    return P[:, None, :] - length_m * np.einsum("kij,jm->kmi", bases, E)
