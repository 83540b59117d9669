"""Linearised Coulomb friction cone: the inscribed m-facet pyramid.

The true cone, in local contact coordinates ``f = (f_n, f_t1, f_t2)``, is
``sqrt(f_t1^2 + f_t2^2) <= mu f_n``. The inscribed pyramid has its m edges ON the
true cone, at azimuths ``theta_j = 2 pi j / m``:

    e_j = (1, mu cos theta_j, mu sin theta_j),            j = 0 .. m-1

and its m facets half-way between, at azimuths ``phi_k = (2k + 1) pi / m``, at the
apothem ``mu cos(pi/m)`` from the axis:

    cos(phi_k) f_t1 + sin(phi_k) f_t2 - mu cos(pi/m) f_n <= 0,   i.e.  A f <= 0.

Every f with ``A f <= 0`` is a non-negative combination of the edges, hence inside
the true cone (the pyramid is inscribed). The pyramid contains the circular cone
of coefficient ``mu cos(pi/m)``, so: cone(mu cos(pi/m)) <= pyramid <= cone(mu).
"""

from __future__ import annotations

import numpy as np

from handgrasp_ros.exceptions import GraspInputError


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
