import json

import numpy as np
import pytest
from grasp_helpers import PALM_DOWN, contact, equator_contacts, random_contacts, three_verdicts

from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.grasp import ReasonCode, analyse_grasp


def test_no_contacts():
    r = analyse_grasp([], np.zeros(3), 0.1, PALM_DOWN)
    assert not r.holds and r.reason_code is ReasonCode.NO_CONTACT and r.reason
    json.dumps(r.to_dict())


def test_cube_from_below_holds_not_closure_then_flipped_gravity():
    below = [contact([0, 0, -0.02], [0, 0, 1], "palm", "palm")]
    r = analyse_grasp(below, np.zeros(3), 0.1, PALM_DOWN)
    assert r.holds and not r.force_closure
    assert r.reason_code is ReasonCode.TOO_FEW_CONTACTS  # one contact: it rests, no grasp
    assert r.reason.startswith("holds against gravity but is not force closure")
    np.testing.assert_allclose(r.forces[0].force_N, [0, 0, 0.1 * 9.80665], atol=1e-6)
    up = analyse_grasp(below, np.zeros(3), 0.1, gravity_direction=(0, 0, 1))
    assert not up.holds and up.reason_code is ReasonCode.GRAVITY_NOT_RESISTIBLE
    assert "palm" in up.reason and "not in the span" in up.reason


def test_one_side_contact_and_infeasible_two():
    r = analyse_grasp([contact([0.02, 0, 0], [-1, 0, 0])], np.zeros(3), 0.1, PALM_DOWN)
    assert not r.holds and r.reason_code is ReasonCode.GRAVITY_NOT_RESISTIBLE
    # two contacts pushing the same way can't hold it
    cs = [contact([0.02, 0, 0.01], [-1, 0, 0], "index"), contact([0.02, 0, -0.01], [-1, 0, 0], "thumb", "thumb_distal")]
    r = analyse_grasp(cs, np.zeros(3), 0.1, PALM_DOWN, mu=0.3)
    assert not r.holds and r.reason_code is ReasonCode.GRAVITY_NOT_RESISTIBLE
    assert "2 contacts (index_distal, thumb_distal)" in r.reason


def test_holds_not_closure_reason_and_to_dict():
    cs = equator_contacts()[:2]
    r = analyse_grasp(cs, np.zeros(3), 0.01, mu=1.0, gravity_direction=(1, 0, 0))
    d = json.loads(json.dumps(r.to_dict()))
    assert d["reason"] == r.reason
    if r.holds:
        assert not r.force_closure and "not force closure" in r.reason and r.level == "WARN"
    for key in ("holds", "reason_code", "forces", "equilibrium", "force_closure", "timings_s", "torque_scale_m"):
        assert key in d


def test_ok_closure_and_residual_on_random():
    rng = np.random.default_rng(11)
    n_hold = 0
    for _ in range(30):
        r = analyse_grasp(random_contacts(5, rng), np.zeros(3), 0.2, PALM_DOWN)
        assert r.reason
        if r.holds:
            n_hold += 1
            assert r.equilibrium.residual_N <= 1e-6
            assert np.all(r.equilibrium.normal_forces >= -1e-9)
    assert n_hold > 5


def test_malformed_input_raises():
    with pytest.raises(GraspInputError):
        analyse_grasp([contact([0, 0, 0], [0, 0, 1])], np.zeros(3), -1.0, PALM_DOWN)
    with pytest.raises(GraspInputError):
        analyse_grasp(equator_contacts(), [0, 0], 0.1, PALM_DOWN)
    with pytest.raises(GraspInputError):
        analyse_grasp(equator_contacts(), np.zeros(3), 0.1, PALM_DOWN, j_s=np.zeros((3, 3)))


def _deep(depth, link="palm", finger="palm"):
    from handgrasp_ros.contacts.contact import Contact

    return Contact(point=np.zeros(3), normal=np.array([0.0, 0.0, 1.0]), finger=finger, link=link, depth=depth)


def test_one_overlap_rule_for_grasp_node_and_the_planner():
    from types import SimpleNamespace

    from std_msgs.msg import Header

    from handgrasp_ros.contacts.closure import GAP_TOL, IN_COLLISION_AT_OPEN
    from handgrasp_ros.grasp import verdict
    from handgrasp_ros.planning.candidate import admissible
    from handgrasp_ros.ros.grasp_msgs import overlap_verdict_msg

    assert verdict.OVERLAP_DEPTH_M == GAP_TOL == 1e-5
    # 5e-5 m: deeper than the touching tolerance. grasp_node analysed it as a contact (its own
    # 1e-4 m) while the planner called the same presentation inadmissible (1e-5 m).
    touching, deep = _deep(0.5e-5), _deep(5e-5, "index_proximal", "index")
    assert verdict.overlapping([touching, deep]) == [deep]

    def ev(palm=(), at_open=()):
        results = {"index": SimpleNamespace(status=IN_COLLISION_AT_OPEN, contacts=tuple(at_open))} if at_open else {}
        return SimpleNamespace(closure=SimpleNamespace(results=results, palm_contacts=list(palm)))

    assert admissible(ev(palm=[touching])) and not admissible(ev(palm=[_deep(5e-5)]))
    assert not admissible(ev(at_open=[deep]))
    st = overlap_verdict_msg(Header(), [deep], "cup", 0.2).status[0]
    kv = {k.key: k.value for k in st.values}
    assert kv["reason_code"] == verdict.ReasonCode.OBJECT_OVERLAPS_HAND.value == "object_overlaps_hand"
    assert st.level == bytes([2]) and st.message == verdict.overlap_reason([deep])
    assert "index_proximal, up to 5e-05 m deep" in st.message and float(kv["overlap_depth_m"]) == 5e-5


def test_levels_and_the_one_cannot_hold_value():
    import math

    from handgrasp_ros.grasp import verdict
    from handgrasp_ros.grasp.verdict import ReasonCode, level

    assert level(True, True, ReasonCode.OK) == "OK"
    assert level(True, False, ReasonCode.OK) == "WARN"
    assert level(True, True, ReasonCode.TOO_FEW_CONTACTS) == "WARN"
    assert level(False, True, ReasonCode.TENSION_OVER_LIMIT) == "ERROR"
    assert verdict.plan_level(True) == "OK" and verdict.plan_level(False) == "ERROR"
    assert math.isnan(verdict.CANNOT_HOLD_N)
    held, over, falls = three_verdicts()
    assert held.holds and held.cable_tension_N == held.required_cable_tension_N == held.tension.total_N
    assert over.reason_code is ReasonCode.TENSION_OVER_LIMIT and math.isnan(over.cable_tension_N)
    assert over.required_cable_tension_N == over.tension.total_N > over.tension.limit_N
    assert math.isnan(falls.cable_tension_N) and math.isnan(falls.required_cable_tension_N)
