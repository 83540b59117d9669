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
