"""The compiled first-contact kernel's inputs: the finger buffer and the call.

``contacts/_geometry.c`` (built by setup.py) is the compiled twin of the Python search loop
(:mod:`handgrasp_ros.contacts.search`) for a planar finger of capsules against objects whose
parts are all queried with coal: the same certified steps (:mod:`handgrasp_ros.contacts.sweep`),
with GJK lower bounds on convex parts' vertices and exact triangle distances on non-convex parts
in place of coal's, and closed forms on analytic spheres, capsules and cylinders. Its ``origins()``
is :meth:`~handgrasp_ros.hand.chain.PlanarChain.origins` on the packed chain. Installed without
a C compiler, :data:`COMPILED` is False and the Python loop runs instead.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from handgrasp_ros.contacts.contact_query import ContactScene
from handgrasp_ros.contacts.sweep import PlanarSweep

try:  # the search loop compiled (contacts/_geometry.c, built by setup.py)
    from handgrasp_ros.contacts import _geometry
except ImportError:  # installed without a C compiler: the same search runs in Python
    _geometry = None

#: True when the compiled kernel is built.
COMPILED = _geometry is not None


def pack_finger(sweep: PlanarSweep, link_radius: Sequence[float]) -> np.ndarray | None:
    """The planar finger as the kernel's float64 buffer, or None unless every link is one capsule.

    Layout (``_geometry.c``, n links): ``[0] n, [1..3] o0, [4..6] w, cum[n], rates[n], V[n],
    step[(n-1) * 9]``, then per link: capsule flag, radius, ``E0[9], E1[9]`` (axis ends as
    ``X1, X2, X3``), ``A0, A1`` (direction-free acceleration bounds), ``P0, P1`` (planar ones),
    ``Z[9]`` (bounding-sphere centre), ``R`` (its radius, ``link_radius``; m throughout)."""
    pl = sweep.chain
    if any(c is None for c in sweep.capsules):
        return None
    out = [float(len(sweep.links)), *pl.o0, *pl.w, *pl.cum, *pl.rates, *(float(v) for v in sweep.speed)]
    for X in pl.step:
        out += X
    for j, (radius, _ends, accel) in enumerate(sweep.capsules):
        out += [1.0, radius, *sweep.ends[j][0], *sweep.ends[j][1], *accel, *sweep.accel[j], *sweep.centre[j],
                float(link_radius[j])]
    return np.array(out, dtype=float)


def search(packed: np.ndarray, scene: ContactScene, s_max: float, gap_tol: float, newton: bool, slab_below: float,
           broad_phase: bool, margin: float) -> tuple:
    """One finger's search in compiled code: ``(code, s, j, d, evaluations, near)`` (code 1: no
    contact up to ``s_max``; else link ``j`` stopped at fold ``s``, distance ``d``; ``near``: per
    (link, part) pair within ``margin`` at the stop ``(link, part, distance, the part's nearest
    point, the capsule's normal there, the capsule's axis ends)``)."""
    return _geometry.search(packed, scene.kernel_object, s_max, gap_tol, int(newton), slab_below, int(broad_phase),
                            margin)
