import numpy as np
import pytest
from scipy.spatial import ConvexHull

from handgrasp_ros.grasp import analyse_grasp, grasp_map
from handgrasp_ros.grasp.contact_model import HARD_FINGER
from handgrasp_ros.grasp.force_closure import primitive_wrenches
from handgrasp_ros.grasp.quality import epsilon_and_volume, sigma_min
from grasp_helpers import equator_contacts, random_contacts


def test_epsilon_matches_default_qhull_and_ball_inside():
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(15):
        cs = random_contacts(5, rng)
        p = np.array([c.point for c in cs])
        n = np.array([c.normal for c in cs])
        W = primitive_wrenches(grasp_map(p, n, np.zeros(3)), HARD_FINGER.cone(0.5, 8), 5)
        eps, vol = epsilon_and_volume(W, 0.03)
        Ws = W.copy()
        Ws[3:] /= 0.03
        hull = ConvexHull(Ws.T)  # default merged hull, independent of the fast options
        ref = max(0.0, float((-hull.equations[:, -1]).min()))
        assert eps == pytest.approx(ref, rel=1e-9, abs=1e-12)
        assert vol == pytest.approx(hull.volume, rel=1e-9)
        checked += eps > 0
    assert checked > 0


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
