import numpy as np
import pytest

from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.grasp import contact_basis
from handgrasp_ros.grasp.contact_frame import contact_bases


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("seed", range(20))
def test_basis_orthonormal_right_handed(seed):
    n = _unit(np.random.default_rng(seed).normal(size=3))
    B = contact_basis(n)
    np.testing.assert_allclose(B.T @ B, np.eye(3), atol=1e-12)
    assert np.linalg.det(B) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(B[:, 0], n, atol=1e-15)
    np.testing.assert_allclose(B[:, 2], np.cross(B[:, 0], B[:, 1]), atol=1e-12)


def test_t1_is_normalized_n_cross_z_away_from_z():
    n = _unit([1.0, 0.2, 0.1])
    B = contact_basis(n)
    np.testing.assert_allclose(B[:, 1], _unit(np.cross(n, [0, 0, 1])), atol=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_near_z_fallback_switches_at_25_degrees(sign):
    def n_at(deg):
        a = np.deg2rad(deg)
        return np.array([np.sin(a), 0.0, sign * np.cos(a)])

    inside = contact_basis(n_at(24.9))  # uses y: t1 = n x y, perpendicular to y
    outside = contact_basis(n_at(25.1))  # uses z: t1 = n x z, perpendicular to z
    np.testing.assert_allclose(inside[:, 1], _unit(np.cross(n_at(24.9), [0, 1, 0])), atol=1e-12)
    np.testing.assert_allclose(outside[:, 1], _unit(np.cross(n_at(25.1), [0, 0, 1])), atol=1e-12)
    assert abs(inside[1, 1]) < 1e-12 and abs(outside[2, 1]) < 1e-12
    # exactly +-z works (n x z would be zero)
    B = contact_basis([0, 0, sign])
    np.testing.assert_allclose(B.T @ B, np.eye(3), atol=1e-12)


def test_vectorised_matches_single():
    rng = np.random.default_rng(3)
    n = rng.normal(size=(7, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    Bs = contact_bases(n)
    for i in range(7):
        np.testing.assert_allclose(Bs[i], contact_basis(n[i]), atol=1e-15)


def test_bad_normal_raises():
    with pytest.raises(GraspInputError):
        contact_basis([0, 0, 0])
    with pytest.raises(GraspInputError):
        contact_basis([np.nan, 0, 1])
