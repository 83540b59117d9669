"""The compiled Lawson-Hanson NNLS (grasp/_nnls.c) against scipy's, its optimality conditions,
and the grasp analysis with either."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_helpers import random_contacts

import handgrasp_ros.grasp.nnls as nnls_module
from handgrasp_ros.grasp import analyse_grasp
from handgrasp_ros.grasp.nnls import nnls


def test_the_compiled_nnls_is_built():
    assert nnls_module._compiled is not None, "handgrasp_ros.grasp._nnls was not built (pip install -e . builds it)"


def _problems(n_problems, seed=0):
    rng = np.random.default_rng(seed)
    for trial in range(n_problems):
        m, n = int(rng.integers(1, 30)), int(rng.integers(1, 120))
        A = rng.normal(size=(m, n)) * 10.0 ** rng.uniform(-3, 3)
        if trial % 3 == 0 and n > 1:  # duplicated columns: rank deficient, degenerate
            A[:, : n // 2] = A[:, n // 2: 2 * (n // 2)]
        yield A, rng.normal(size=m) * 10.0 ** rng.uniform(-3, 3)


def test_nnls_agrees_with_scipy_and_satisfies_kkt():
    for A, b in _problems(1500):
        x, rnorm, info = nnls(A, b, 10 * A.shape[1])
        xs, rs, _ = nnls(A, b, 10 * A.shape[1], compiled=False)
        bn = np.linalg.norm(b)
        assert info == 1
        assert (x >= 0.0).all()
        assert rnorm == pytest.approx(rs, abs=1e-12 * bn)  # the same optimum (x may differ when degenerate)
        assert np.linalg.norm(A @ x - b) == pytest.approx(rnorm, abs=1e-12 * (1.0 + bn))
        # KKT: w = A'(b - A x) <= 0, and w_j = 0 where x_j > 0 (relative to ||A||_1 ||b||)
        w = A.T @ (b - A @ x)
        scale = np.abs(A).sum(axis=0).max() * bn
        assert w.max() <= 1e-12 * scale
        assert np.abs(w[x > 0]).max(initial=0.0) <= 1e-12 * scale


def test_nnls_known_answers():
    # b in the interior of the cone of A's columns: zero residual, the unique x
    A = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    x, r, info = nnls(A, np.array([2.0, 3.0]), 30)
    assert info == 1 and r == 0.0
    np.testing.assert_allclose(A @ x, [2.0, 3.0], atol=1e-15)
    # b outside: the projection onto the cone {x1 e1 + x2 e2, x >= 0} of (-1, 2) is (0, 2)
    x, r, info = nnls(np.eye(2), np.array([-1.0, 2.0]), 20)
    np.testing.assert_allclose(x, [0.0, 2.0])
    assert r == pytest.approx(1.0)
    # b = 0: x = 0
    x, r, info = nnls(np.ones((3, 4)), np.zeros(3), 40)
    assert info == 1 and r == 0.0 and not x.any()


def test_bad_arrays_raise_value_errors():
    from handgrasp_ros.grasp import _nnls

    A, b, x = np.ones((3, 4)), np.ones(3), np.empty(4)
    with pytest.raises(ValueError, match="rows"):
        _nnls.nnls(A, np.ones(2), 10, x)
    with pytest.raises(ValueError, match="2-D"):
        _nnls.nnls(np.ones(4), b, 10, x)
    with pytest.raises(ValueError, match="float64"):
        _nnls.nnls(A.astype(np.float32), b, 10, x)
    with pytest.raises(ValueError, match="empty"):
        _nnls.nnls(np.ones((3, 0)), b, 10, np.empty(0))


@pytest.mark.parametrize("k", [3, 5, 8])
def test_analysis_is_the_same_with_scipys_nnls(monkeypatch, k):
    """Forces, tensions, closure and verdicts with the compiled NNLS equal scipy's."""
    rng = np.random.default_rng(k)
    dx = {f: 0.02 for f in ("thumb", "index", "middle", "ring", "pinky")}
    runs = []
    for compiled in (True, False):
        monkeypatch.setattr(nnls_module, "_compiled", nnls_module._compiled if compiled else None)
        rng = np.random.default_rng(k)
        out = []
        for _ in range(25):
            cs = random_contacts(k, rng)
            J = 0.01 * np.array([c.normal for c in cs])
            out.append(analyse_grasp(cs, np.zeros(3), 0.2, j_s=J, dx_ds=dx, gravity_direction=rng.normal(size=3)))
        runs.append(out)
    held = 0
    for a, b in zip(*runs):
        assert (a.holds, a.reason_code, a.force_closure) == (b.holds, b.reason_code, b.force_closure)
        assert a.force_closure_margin == pytest.approx(b.force_closure_margin, abs=1e-9)
        if a.equilibrium is not None and a.equilibrium.feasible:
            held += 1
            np.testing.assert_allclose(a.equilibrium.f, b.equilibrium.f, atol=1e-9)
            # the least total tension is unique; its forces need not be (a degenerate LP-like QP)
            assert a.tension.total_N == pytest.approx(b.tension.total_N, rel=1e-6, abs=1e-9)
    assert held >= 5
