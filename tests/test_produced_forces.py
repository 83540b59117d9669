"""The forces the hand produces at one pull (grasp.produced) against closed forms."""

import math

import numpy as np
import pytest

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.grasp.produced import CompliantGrasp, pull_range

L = 0.05   # m of contact motion per unit fold (the finger pushes along its normal)
X = 0.02   # m of cable per unit fold
W = 2.0    # N, the object's weight, along -z
MU = 0.5


def _pinch(alpha: float = 0.0, a: float = 0.02) -> CompliantGrasp:
    """Two fingers squeeze an object from +-x; each contact normal is tilted up by ``alpha``."""
    n1 = np.array([-math.cos(alpha), 0.0, math.sin(alpha)])
    n2 = np.array([math.cos(alpha), 0.0, math.sin(alpha)])
    contacts = [Contact(np.array([a, 0.0, 0.0]), n1, "index", "index_distal"),
                Contact(np.array([-a, 0.0, 0.0]), n2, "thumb", "thumb_distal")]
    j_s = np.array([L * n1, L * n2])
    w_ext = np.array([0.0, 0.0, -W, 0.0, 0.0, 0.0])
    return CompliantGrasp(contacts, np.zeros(3), j_s, {"index": X, "thumb": X}, w_ext, MU)


def test_a_two_finger_pinch_at_equal_tensions_gives_the_closed_form_forces():
    grasp = _pinch()
    T = 10.0
    res = grasp.forces_at({"index": T, "thumb": T})
    # each finger's tension reaches its contact as f_n = T dx/ds / L; the weight splits evenly
    np.testing.assert_allclose(res.normal_N, [T * X / L] * 2, rtol=1e-9)
    np.testing.assert_allclose(res.forces[:, 2], [W / 2, W / 2], rtol=1e-9)
    np.testing.assert_allclose(res.forces.sum(axis=0), [0.0, 0.0, W], atol=1e-9)
    assert res.holds


def test_the_least_pull_of_a_pinch_is_where_friction_carries_the_weight():
    # whippletree, equal shares: T = P / 2 per finger; holds when W / 2 <= mu T X / L
    pr = pull_range(_pinch(), {"index": 0.5, "thumb": 0.5}, max_pull_N=200.0)
    assert pr.least_pull_N == pytest.approx(W * L / (MU * X), rel=1e-3)
    assert pr.most_pull_N == 200.0 and not pr.ejects_above
    below = _pinch().forces_at({"index": 0.49 * pr.least_pull_N, "thumb": 0.49 * pr.least_pull_N})
    assert not below.holds and "moves away" in below.reason


def test_a_wedge_holds_in_a_pull_range_and_is_ejected_above_it():
    alpha = 0.6  # tan(alpha) > mu: a hard squeeze pushes the object out along the wedge
    pr = pull_range(_pinch(alpha), {"index": 0.5, "thumb": 0.5}, max_pull_N=200.0)
    lo = W * L / (X * (math.sin(alpha) + MU * math.cos(alpha)))
    hi = W * L / (X * (math.sin(alpha) - MU * math.cos(alpha)))
    assert pr.least_pull_N == pytest.approx(lo, rel=1e-3)
    assert pr.most_pull_N == pytest.approx(hi, rel=1e-3)
    assert pr.ejects_above


def test_a_finger_without_tension_carries_only_what_its_stop_allows():
    # the thumb unpulled: the index pushes the object until the thumb is at its open limit
    grasp = _pinch()
    free = grasp.forces_at({"index": 10.0, "thumb": 0.0})
    assert not free.holds and "moves away" in free.reason  # nothing stops the push
    stopped = CompliantGrasp(grasp_contacts := [
        Contact(np.array([0.02, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), "index", "index_distal"),
        Contact(np.array([-0.02, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), "thumb", "thumb_distal")],
        np.zeros(3), np.array([[-L, 0, 0], [L, 0, 0]]), {"index": X, "thumb": X},
        np.array([0.0, 0.0, -W, 0, 0, 0]), MU, fold_room={"thumb": (-1e-4, 1.0)})
    assert len(grasp_contacts) == 2
    res = stopped.forces_at({"index": 10.0, "thumb": 0.0})
    # the thumb at its stop pushes back as hard as the index presses
    np.testing.assert_allclose(res.normal_N, [10.0 * X / L] * 2, rtol=1e-6)
    assert res.holds and res.at_limit == ("thumb",)


def test_an_object_that_slips_settles_onto_a_link_a_gap_away():
    # the pinch below its least pull slides; 1 mm below the object the palm catches it
    T, gap = 0.49 * W * L / (MU * X) / 2, 1e-3
    n1, n2 = np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    contacts = [Contact(np.array([0.02, 0.0, 0.0]), n1, "index", "index_distal"),
                Contact(np.array([-0.02, 0.0, 0.0]), n2, "thumb", "thumb_distal"),
                Contact(np.array([0.0, 0.0, -0.02]), np.array([0.0, 0.0, 1.0]), "palm", "palm")]
    j_s = np.array([L * n1, L * n2, np.zeros(3)])
    w_ext = np.array([0.0, 0.0, -W, 0.0, 0.0, 0.0])
    grasp = CompliantGrasp(contacts, np.zeros(3), j_s, {"index": X, "thumb": X}, w_ext, MU, gaps=[0.0, 0.0, gap])
    res = grasp.forces_at({"index": T, "thumb": T})
    assert res.holds
    # the pinch slides at its friction limit, the palm carries the rest of the weight
    f_pinch = MU * T * X / L
    assert res.normal_N[2] == pytest.approx(W - 2 * f_pinch, rel=1e-6)
    np.testing.assert_allclose(res.normal_N[:2], [T * X / L] * 2, rtol=1e-6)
    np.testing.assert_allclose(res.forces[:2, 2], [f_pinch] * 2, rtol=1e-6)  # at the friction limit
    assert res.displacement_m == pytest.approx(gap + (W - 2 * f_pinch) / grasp.k_n, rel=1e-2)
    # without the palm below it the same pinch lets the object go
    alone = CompliantGrasp(contacts[:2], np.zeros(3), j_s[:2], {"index": X, "thumb": X}, w_ext, MU)
    assert not alone.forces_at({"index": T, "thumb": T}).holds


# ---------------------------------------------------------------- the finger as printed (issue 27)
def _two_link(theta, lengths=(0.045, 0.03)):
    """A planar two-link finger in the palm's x-z plane, joint axes +y (flexion turns the links
    from +x toward -z): the joint origins and the unit directions e_j of the links, and
    m_j = y x e_j, the way flexion moves a link's points."""
    y = np.array([0.0, 1.0, 0.0])
    phi = np.cumsum(theta)
    e = [np.array([math.cos(p), 0.0, -math.sin(p)]) for p in phi]
    o = [np.zeros(3), lengths[0] * e[0]]
    return o, e, [np.cross(y, ej) for ej in e]


def _joint_jacobian(o, p, link):
    """(3, 2): the velocity of point ``p`` on link ``link`` per radian of each joint (w_j x (p - o_j))."""
    y = np.array([0.0, 1.0, 0.0])
    return np.stack([np.cross(y, p - o[j]) if j <= link else np.zeros(3) for j in range(2)], axis=1)


def _tendon(theta, r, k, room=None):
    from handgrasp_ros.grasp.produced import TendonJoints

    return TendonJoints(("index_mcp", "index_pip"), ("index", "index"), r, k, theta, room)


def test_a_tendon_finger_pressing_a_wall_with_both_links_balances_each_joint():
    """Closed form (mu 0, rigid contacts): the distal joint carries only the distal contact,
    tau_2 = r_2 T - k_2 theta_2 = a_2 f_2; the proximal one both, tau_1 = a_1 f_1 + (L_1 cos
    theta_2 + a_2) f_2."""
    theta, r, k = np.array([0.3, 0.4]), np.array([0.02, 0.004]), np.array([0.01, 0.008])
    L1, a1, a2, T = 0.045, 0.02, 0.015, 10.0
    o, e, m = _two_link(theta, (L1, 0.03))
    p1, p2 = a1 * e[0], o[1] + a2 * e[1]
    contacts = [Contact(p1, m[0], "index", "index_proximal"), Contact(p2, m[1], "index", "index_middle")]
    J = np.stack([_joint_jacobian(o, p1, 0), _joint_jacobian(o, p2, 1)])
    grasp = CompliantGrasp(contacts, np.zeros(3), J, {}, np.zeros(6), mu=0.0, k_n=1e9, joints=_tendon(theta, r, k))
    F, ok = grasp.squeeze({"index": T})
    tau = r * T - k * theta
    f2 = tau[1] / a2
    f1 = (tau[0] - (L1 * math.cos(theta[1]) + a2) * f2) / a1
    assert ok and f1 > 0 and f2 > 0
    np.testing.assert_allclose(F, [f1 * m[0], f2 * m[1]], rtol=1e-5, atol=1e-9)
    # each joint's own balance, J_j^T f = r_j T - k_j theta_j (the cords at the grasp's angles)
    np.testing.assert_allclose(np.einsum("kij,ki->j", J, F), tau, rtol=1e-5)


def test_a_tendon_finger_pressing_a_wall_with_its_tip_needs_friction_for_the_proximal_joint():
    """Closed form: one contact on the distal link, f = f_n n + f_t e_2 with tau_2 = a_2 f_n and
    tau_1 = L_1 sin(theta_2) f_t + (L_1 cos theta_2 + a_2) f_n; it sticks where |f_t| <= mu f_n,
    and without friction the contact pushes the proximal joint open, to its stop."""
    theta, r, k = np.array([0.2, 1.0]), np.array([0.0056, 0.0056]), np.array([0.011, 0.008])
    L1, a2, T, mu = 0.045, 0.025, 12.0, 1.0
    o, e, m = _two_link(theta, (L1, 0.03))
    p = o[1] + a2 * e[1]
    contact = [Contact(p, m[1], "index", "index_middle")]
    J = _joint_jacobian(o, p, 1)[None]
    tau = r * T - k * theta
    f_n = tau[1] / a2
    f_t = (tau[0] - (L1 * math.cos(theta[1]) + a2) * f_n) / (L1 * math.sin(theta[1]))
    assert abs(f_t) <= mu * f_n
    grasp = CompliantGrasp(contact, np.zeros(3), J, {}, np.zeros(6), mu=mu, k_n=1e9, joints=_tendon(theta, r, k))
    F, ok = grasp.squeeze({"index": T})
    assert ok
    np.testing.assert_allclose(F[0], f_n * m[1] + f_t * e[1], rtol=1e-5, atol=1e-9)
    # frictionless, the normal force that balances the distal joint over-balances the proximal one
    slick = CompliantGrasp(contact, np.zeros(3), J, {}, np.zeros(6), mu=0.0, k_n=1e9,
                           joints=_tendon(theta, r, k, room=[(-0.2, 0.3), (-1.0, 0.5)]))
    res = slick.forces_at({"index": T})
    assert "index_mcp" in res.at_limit
