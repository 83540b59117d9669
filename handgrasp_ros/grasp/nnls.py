"""Non-negative least squares, ``min ||A x - b|| s.t. x >= 0``, for the small dense problems
of the grasp analysis (the LDPs of :mod:`~handgrasp_ros.grasp.ldp`, the closure certificate
of :mod:`~handgrasp_ros.grasp.force_closure`).

Lawson & Hanson's algorithm, compiled (``grasp/_nnls.c``, built by setup.py): the same
algorithm as scipy's ``nnls``, whose fixed cost per call (~20-100 us on a 5-contact grasp's
10 x 45 problems) was a third of the analysis; without the compiled module (no C compiler at
install) scipy's runs. Both are checked against each other in the tests.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize._nnls import _nnls as _scipy_nnls

try:
    from handgrasp_ros.grasp import _nnls as _compiled
except ImportError:  # installed without a C compiler
    _compiled = None


def nnls(A: np.ndarray, b: np.ndarray, maxiter: int, compiled: bool = True) -> tuple[np.ndarray, float, int]:
    """``(x, ||A x - b||, info)``; info 1: solved, otherwise the iteration limit was reached.

    ``A`` (m, n) and ``b`` (m,) float64; ``compiled=False`` uses scipy's implementation.
    """
    if compiled and _compiled is not None:
        x = np.empty(A.shape[1])
        rnorm, info = _compiled.nnls(np.ascontiguousarray(A, dtype=float), np.ascontiguousarray(b, dtype=float),
                                     int(maxiter), x)
        return x, rnorm, info
    return _scipy_nnls(A, b, maxiter)
