"""The topic contract as the ROS graph shows it: every topic a suite node publishes or subscribes is
in ``topics.TOPIC_TYPES`` with that type, and bag_recorder's default recording covers all of them.

The nodes run as installed executables; what they offer is read from the graph (DDS discovery),
as ``ros2 node info`` reads it, not from the code.
"""

from __future__ import annotations

import time

from handgrasp_ros import topics

#: ROS's own topics every node has.
ROS_INTERNAL = {"/rosout", "/parameter_events"}


def _node_endpoints(listener, name: str) -> tuple[dict, dict]:
    """(published topic -> types, subscribed topic -> types) of the nodes called ``name``, from
    every topic's endpoint list. (Asked by node name, the graph answered with a stopped node of an
    earlier test of the same name, with no endpoints, for 30 s under load.)"""
    node = listener.node
    pubs: dict[str, list[str]] = {}
    subs: dict[str, list[str]] = {}
    for topic, _ in node.get_topic_names_and_types():
        for out, infos in ((pubs, node.get_publishers_info_by_topic(topic)),
                           (subs, node.get_subscriptions_info_by_topic(topic))):
            for info in infos:
                if info.node_name == name and info.topic_type not in out.setdefault(topic, []):
                    out[topic].append(info.topic_type)
    return {t: v for t, v in pubs.items() if v}, {t: v for t, v in subs.items() if v}


def _endpoints(listener, name: str, proc, want_publishers: int, want_subscriptions: int = 0) -> tuple[dict, dict]:
    """:func:`_node_endpoints` once discovery has shown at least ``want_publishers`` of the
    node's publishers and ``want_subscriptions`` of its subscriptions, and its endpoints stop
    changing for 1 s (a node that reads its object's owner first creates its endpoints later:
    "stable for 1 s" alone once returned rerun_node with none)."""
    deadline, last, stable_since = time.monotonic() + 60, None, time.monotonic()
    while True:
        assert proc.alive(), proc.log()[-3000:]
        pubs, subs = _node_endpoints(listener, name)
        now = (sorted(pubs), sorted(subs))
        if now != last:
            last, stable_since = now, time.monotonic()
        elif (len(set(pubs) - ROS_INTERNAL) >= want_publishers and len(set(subs) - ROS_INTERNAL) >= want_subscriptions
              and time.monotonic() - stable_since > 1.0):
            return pubs, subs
        assert time.monotonic() < deadline, f"{name}: publishers {sorted(pubs)}, subscriptions {sorted(subs)}"
        time.sleep(0.1)


def _outside_the_contract(endpoints: dict) -> dict:
    return {t: ty for t, ty in endpoints.items()
            if t not in ROS_INTERNAL and (t not in topics.TOPIC_TYPES or ty != [topics.TOPIC_TYPES[t]])}


def test_every_topic_of_the_suite_is_in_the_contract(start_node, listener, tmp_path):
    nodes = {  # node -> (extra arguments, publishers it has at least[, subscriptions it has at least])
        # 1 Hz: the pipeline idles (at the default rate it would analyse a grasp per joint state
        # for the whole test, beside whatever the other test worker is timing)
        "cable_node": (("rate_hz:=1.0",), 3),
        "kinematics_node": ((), 3),
        "contact_node": (("shape:=sphere", "radius:=0.03"), 2),
        "grasp_node": (("shape:=sphere", "radius:=0.03"), 11),
        "grasp_planner_node": ((), 5),
        "rerun_node": ((f"save:={tmp_path / 'contract.rrd'}",), 0, 15),
    }
    seen: dict[str, tuple[dict, dict]] = {}
    for name, (args, n_pub, *n_sub) in nodes.items():
        proc = start_node(name, *args)
        seen[name] = _endpoints(listener, name, proc, n_pub, *n_sub)
    for name, (pubs, subs) in seen.items():
        assert not _outside_the_contract(pubs), f"{name} publishes {_outside_the_contract(pubs)}"
        assert not _outside_the_contract(subs), f"{name} subscribes {_outside_the_contract(subs)}"
    grasp_pubs = set(seen["grasp_node"][0])
    # every finger's wrench and the palm's (published when the palm touches)
    assert {topics.finger_wrench(f) for f in (*topics.FINGERS, "palm")} <= grasp_pubs
    assert topics.finger_wrench("palm") in seen["rerun_node"][1]  # drawn when it comes


def test_bag_recorder_records_every_topic_of_the_contract_by_default(start_node, listener, tmp_path):
    proc = start_node("bag_recorder", f"output:={tmp_path / 'all'}")
    deadline = time.monotonic() + 60
    while True:
        _, subs = _node_endpoints(listener, "bag_recorder")
        missing = {t: ty for t, ty in topics.TOPIC_TYPES.items() if subs.get(t) != [ty]}
        if not missing:
            break
        assert proc.alive(), proc.log()[-3000:]
        assert time.monotonic() < deadline, f"bag_recorder does not subscribe {missing}"
        time.sleep(0.1)
    assert topics.finger_wrench("palm") in subs
