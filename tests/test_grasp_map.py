import numpy as np
import pytest

from handgrasp_ros.grasp import contact_basis, grasp_map
from handgrasp_ros.grasp.friction_cone import pyramid_edges, pyramid_facets


def test_two_contact_hard_finger_blocks_by_hand():
    c = np.array([0.01, -0.02, 0.03])
    p = np.array([[0.04, -0.02, 0.03], [0.01, 0.01, 0.03]])
    n = np.array([[-1.0, 0, 0], [0, -1.0, 0]])
    G = grasp_map(p, n, c)
    assert G.shape == (6, 6)
    # contact 0: r = (0.03, 0, 0); n = -x; n far from z so t1 = n x z = (-x) x z = +y; t2 = n x t1 = -z
    B0 = np.array([[-1, 0, 0], [0, 1, 0], [0, 0, -1.0]]).T
    np.testing.assert_allclose(G[:3, :3], B0, atol=1e-15)
    r0 = np.array([0.03, 0, 0])
    # r x n = 0; r x t1 = 0.03 x * y = 0.03 z; r x t2 = 0.03 x * (-z) = 0.03 y
    np.testing.assert_allclose(G[3:, :3], np.array([[0, 0, 0], [0, 0, 0.03], [0, 0.03, 0]]).T, atol=1e-15)
    np.testing.assert_allclose(G[3:, :3], np.cross(r0, B0.T).T, atol=1e-15)
    # contact 1: r = (0, 0.03, 0), n = -y, t1 = (-y) x z = -x, t2 = n x t1 = -z
    B1 = np.array([[0, -1, 0], [-1, 0, 0], [0, 0, -1.0]]).T
    np.testing.assert_allclose(G[:3, 3:], B1, atol=1e-15)
    np.testing.assert_allclose(G[3:, 3:], np.array([[0, 0, 0], [0, 0, 0.03], [-0.03, 0, 0]]).T, atol=1e-15)


def test_torque_rows_are_r_cross_B_and_shapes_per_model():
    rng = np.random.default_rng(1)
    p = rng.normal(size=(4, 3)) * 0.03
    n = rng.normal(size=(4, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    c = np.array([0.001, 0.002, -0.003])
    G = grasp_map(p, n, c)
    for i in range(4):
        B = contact_basis(n[i])
        np.testing.assert_allclose(G[:3, 3 * i:3 * i + 3], B, atol=1e-14)
        np.testing.assert_allclose(G[3:, 3 * i:3 * i + 3], np.cross(p[i] - c, B.T).T, atol=1e-14)
    Gf = grasp_map(p, n, c, "frictionless")
    assert Gf.shape == (6, 4)
    np.testing.assert_allclose(Gf, G[:, ::3], atol=1e-15)
    Gs = grasp_map(p, n, c, "soft_finger")
    assert Gs.shape == (6, 16)
    for i in range(4):
        np.testing.assert_allclose(Gs[:, 4 * i:4 * i + 3], G[:, 3 * i:3 * i + 3], atol=1e-15)
        np.testing.assert_allclose(Gs[:, 4 * i + 3], np.r_[0, 0, 0, n[i]], atol=1e-15)


@pytest.mark.parametrize("m", [3, 4, 8, 16])
def test_pyramid_inscribed(m):
    mu = 0.7
    A = pyramid_facets(mu, m)
    E = pyramid_edges(mu, m)
    # edges lie on the true cone and satisfy every facet (two with equality)
    np.testing.assert_allclose(np.hypot(E[1], E[2]), mu * E[0], atol=1e-14)
    assert np.all(A @ E <= 1e-12)
    assert np.all(np.sum(np.abs(A @ E) < 1e-12, axis=0) == 2)
    # random points satisfying A f <= 0 are inside the true cone; the apothem is mu cos(pi/m)
    rng = np.random.default_rng(m)
    f = np.vstack((np.ones(20000), rng.uniform(-mu, mu, size=(2, 20000))))
    inside = np.all(A @ f <= 0, axis=0)
    assert np.all(np.hypot(f[1, inside], f[2, inside]) <= mu * f[0, inside] + 1e-12)
    r_in = mu * np.cos(np.pi / m) * 0.999
    th = rng.uniform(0, 2 * np.pi, 1000)
    assert np.all(A @ np.vstack((np.ones(1000), r_in * np.cos(th), r_in * np.sin(th))) <= 0)
