"""The one flattening of a grasp result (grasp.result_row) and how each reader maps it."""

import math

from grasp_helpers import three_verdicts
from std_msgs.msg import Header

from handgrasp_ros.grasp import ReasonCode
from handgrasp_ros.grasp.result_row import finite_or_none, result_fields
from handgrasp_ros.ros.grasp_msgs import VERDICT_KEYS, key_value, verdict_msg

FINGER_LOADS = ("normal_force_thumb_N", "normal_force_index_N", "normal_force_middle_N")


def _grasps():
    return three_verdicts()


def test_the_fields_say_cannot_hold_once():
    held, over, falls = _grasps()
    h, o, f = result_fields(held), result_fields(over), result_fields(falls)
    assert h["cable_tension_N"] == h["required_cable_tension_N"] == held.tension.total_N > 0
    assert h["level"] == "OK" and h["contacts"] == 3 and set(FINGER_LOADS) <= set(h)
    assert h["cable_tension_thumb_N"] + h["cable_tension_index_N"] + h["cable_tension_middle_N"] \
        == h["cable_tension_N"]
    # over the limit: it cannot hold (NaN), the tension it would need is kept
    assert o["reason_code"] == ReasonCode.TENSION_OVER_LIMIT.value and o["level"] == "ERROR"
    assert math.isnan(o["cable_tension_N"]) and o["required_cable_tension_N"] == over.tension.total_N
    assert o["cable_tension_ratio"] == over.tension.ratio > 1
    assert math.isnan(f["cable_tension_N"]) and math.isnan(f["required_cable_tension_N"]) and math.isnan(f["epsilon"])
    assert finite_or_none(f["cable_tension_N"]) is None and finite_or_none(2.5) == 2.5 and finite_or_none(None) is None


def test_the_verdict_message_is_the_row():
    for r in _grasps():
        row = result_fields(r)
        kv = {k.key: k.value for k in verdict_msg(r, Header(), "cup", 0.3, 0.002).status[0].values}
        for k in VERDICT_KEYS:
            assert kv[k] == key_value(k, row[k]).value, k
        assert {k for k in kv if k.startswith("normal_force_")} == {k for k in row if k.startswith("normal_force_")}
        assert kv["object"] == "cup" and kv["solve_time_ms"] == "2"
    over = _grasps()[1]
    kv = {k.key: k.value for k in verdict_msg(over, Header(), "cup", 0.3, 0.0).status[0].values}
    assert kv["cable_tension_N"] == "nan" and float(kv["required_cable_tension_N"]) > 0
