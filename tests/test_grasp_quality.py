import numpy as np
import pytest
from grasp_helpers import equator_contacts, random_contacts
from scipy.spatial import ConvexHull

from handgrasp_ros.grasp import analyse_grasp, grasp_map
from handgrasp_ros.grasp.contact_model import HARD_FINGER
from handgrasp_ros.grasp.force_closure import primitive_wrenches
from handgrasp_ros.grasp.quality import ferrari_canny_epsilon, sigma_min, wrench_hull_volume


def _full_hull_reference(W, L):
    """Epsilon and volume from the default merged qhull hull of all points (independent)."""
    Ws = W.copy()
    Ws[3:] /= L
    hull = ConvexHull(Ws.T)
    return max(0.0, float((-hull.equations[:, -1]).min())), hull.volume


@pytest.mark.parametrize("k,mu,m,spread", [(5, 0.5, 8, 0.3), (4, 0.8, 4, 0.2), (3, 1.0, 16, 0.1), (5, 0.8, 8, 0.6)])
def test_epsilon_equals_the_nearest_facet_of_the_whole_hull(k, mu, m, spread):
    rng = np.random.default_rng(5 + k + m)
    checked = 0
    for _ in range(25):
        cs = random_contacts(k, rng, spread=spread)
        p = np.array([c.point for c in cs])
        n = np.array([c.normal for c in cs])
        W = primitive_wrenches(grasp_map(p, n, np.zeros(3)), HARD_FINGER.cone(mu, m), k)
        eps_ref, vol_ref = _full_hull_reference(W, 0.03)
        assert ferrari_canny_epsilon(W, 0.03) == pytest.approx(eps_ref, rel=1e-9, abs=1e-12)
        assert wrench_hull_volume(W, 0.03) == pytest.approx(vol_ref, rel=1e-9)
        checked += eps_ref > 0
    assert checked >= 3  # enough force-closure sets for the nearest-facet search to matter


def test_epsilon_ball_is_inside_and_touches_the_hull():
    # independent of qhull: every direction's support value is >= eps, and one equals it
    rng = np.random.default_rng(11)
    cs = equator_contacts() + random_contacts(2, rng)
    p = np.array([c.point for c in cs])
    n = np.array([c.normal for c in cs])
    W = primitive_wrenches(grasp_map(p, n, np.zeros(3)), HARD_FINGER.cone(0.7, 8), len(cs))
    eps = ferrari_canny_epsilon(W, 0.03)
    assert eps > 0
    P = W.copy()
    P[3:] /= 0.03
    u = rng.normal(size=(20000, 6))
    u /= np.linalg.norm(u, axis=1)[:, None]
    h = (u @ P).max(axis=1)
    assert h.min() >= eps - 1e-12
    assert h.min() < 3 * eps  # sampled directions come near the touching facet


def test_epsilon_on_duplicate_and_degenerate_wrenches():
    cs = equator_contacts()
    p = np.array([c.point for c in cs])
    n = np.array([c.normal for c in cs])
    W0 = primitive_wrenches(grasp_map(p, n, np.zeros(3)), HARD_FINGER.cone(0.0, 8), 3)  # mu = 0: 3 points
    assert ferrari_canny_epsilon(W0, 0.03) == 0.0 and wrench_hull_volume(W0, 0.03) == 0.0
    W = primitive_wrenches(grasp_map(p, n, np.zeros(3)), HARD_FINGER.cone(0.5, 8), 3)
    doubled = np.hstack([W, W])  # coincident contacts: the same hull
    assert ferrari_canny_epsilon(doubled, 0.03) == pytest.approx(ferrari_canny_epsilon(W, 0.03), abs=1e-12)


def test_volume_only_when_asked():
    cs = equator_contacts()
    assert analyse_grasp(cs, np.zeros(3), 0.2, compute_epsilon=True).volume is None
    r = analyse_grasp(cs, np.zeros(3), 0.2, compute_epsilon=True, compute_volume=True)
    assert r.volume is not None and r.volume > 0
    assert r.to_dict()["volume"] == pytest.approx(r.volume)


def test_torque_scale_reported_and_used():
    r1 = analyse_grasp(equator_contacts(), np.zeros(3), 0.2, compute_epsilon=True)
    r2 = analyse_grasp(equator_contacts(), np.zeros(3), 0.2, compute_epsilon=True, characteristic_length=0.3)
    assert r1.torque_scale_m == pytest.approx(0.03)  # default: object radius (contact distance)
    assert r2.torque_scale_m == 0.3
    assert r1.epsilon != pytest.approx(r2.epsilon)
    assert r1.to_dict()["torque_scale_m"] == pytest.approx(0.03)


def test_epsilon_zero_without_closure_and_sigma_min():
    cs = equator_contacts()[:2]
    r = analyse_grasp(cs, np.zeros(3), 0.2, compute_epsilon=True)
    assert not r.force_closure and r.epsilon == 0.0
    assert analyse_grasp(cs, np.zeros(3), 0.2).epsilon is None  # None = only when closure
    G = np.hstack([np.eye(6)] * 2)
    G[3:] *= 2.0
    assert sigma_min(G, 2.0) == pytest.approx(np.sqrt(2))
