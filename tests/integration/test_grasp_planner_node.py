"""grasp_planner_node in its own process: ~/plan over DDS, latched results for a late subscriber."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray, PoseStamped
from rcl_interfaces.srv import GetParameters
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from handgrasp_ros import topics
from handgrasp_ros.evaluation import evaluate_grasp
from handgrasp_ros.objects import load_object
from handgrasp_ros.settings import GraspSettings
from handgrasp_ros.spatial import quat_to_matrix
from tests.integration.ros_harness import MATCH_SETTLE_S

# mass 0: density x volume (the shared default mass is the cup's 0.2 kg)
BOX = ("shape:=box", "size:=[0.05,0.09,0.05]", "mass:=0.0", "gravity_direction:=[0.0,-1.0,0.0]")


def _call(listener, name: str, srv_type, request, timeout: float = 120.0):
    client = listener.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=30.0), f"{name} not offered"
    # the server in the graph has not always matched this new client yet (a request sent before
    # that is lost, and ~/plan is not one to send twice): as after a topic match, settle
    time.sleep(MATCH_SETTLE_S)
    fut = client.call_async(request)
    done = threading.Event()
    fut.add_done_callback(lambda _f: done.set())
    assert done.wait(timeout), f"{name} did not answer within {timeout} s"
    listener.destroy(client)
    return fut.result()


def _pose_matrix(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix((p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z))
    T[:3, 3] = [p.position.x, p.position.y, p.position.z]
    return T


def test_plan_service_and_latched_results(start_node, listener, kin):
    node = start_node("grasp_planner_node", *BOX, "budget:=80", "top:=4", "robust_top:=2", "robust_samples:=5",
                      "apply_best:=true")
    listener.subscribe(topics.OBJECT_POSE, PoseStamped)
    listener.wait_for_publishers(topics.OBJECT_POSE)
    res = _call(listener, "/grasp_planner_node/plan", Trigger, Trigger.Request())
    assert res.success, res.message
    assert "box" in res.message and "holds with" in res.message
    assert node.alive()

    # a late subscriber gets every result (transient local)
    for topic, typ in ((topics.PLAN_POSES, PoseArray), (topics.PLAN_SCORES, Float64MultiArray),
                       (topics.PLAN_VERDICTS, DiagnosticArray), (topics.PLAN_JOINT_STATES, JointState)):
        listener.subscribe(topic, typ, latched=True)
    poses = listener.wait_for(topics.PLAN_POSES, procs=[node])[-1]
    scores = listener.wait_for(topics.PLAN_SCORES, procs=[node])[-1]
    verdicts = listener.wait_for(topics.PLAN_VERDICTS, procs=[node])[-1]
    joints = listener.wait_for(topics.PLAN_JOINT_STATES, procs=[node])[-1]
    assert poses.header.frame_id == topics.PALM_FRAME and len(poses.poses) == 4
    assert [d.label for d in scores.layout.dim] == ["candidates", "total_tension_N,tension_ratio,hold_probability,epsilon"]
    rows = np.array(scores.data).reshape(4, 4)
    assert len(verdicts.status) == 4 and verdicts.status[0].level == DiagnosticStatus.OK
    assert not math.isnan(rows[0, 2]) and 0.0 <= rows[0, 2] <= 1.0  # hold probability of the best
    assert math.isnan(rows[3, 2])  # not computed past robust_top
    # the best pose, judged by the core on its own, needs the published tension
    T = _pose_matrix(poses.poses[0])
    obj = load_object({"shape": "box", "size": [0.05, 0.09, 0.05]}).with_pose(T)
    ev = evaluate_grasp(kin, obj, GraspSettings(gravity_direction=(0.0, -1.0, 0.0)))
    assert ev.result.holds
    assert ev.result.tension.total_N == pytest.approx(rows[0, 0], rel=1e-5, abs=1e-7)
    assert np.allclose(np.array(joints.position), ev.angles, atol=1e-9)
    # the forces behind the reported pull, contact by contact, are the core's; the reported hold
    # probability lies in its 95 % interval
    kv = {v.key: v.value for v in verdicts.status[0].values}
    links, forces = [], []
    for part in kv["contact_forces_N"].split("; "):
        name, *f = part.split()
        links.append(name)
        forces.append([float(x) for x in f])
    assert links == [c.link for c in ev.result.contacts]
    np.testing.assert_allclose(forces, ev.result.contact_forces_N, atol=1e-5)
    lo, hi = (float(x) for x in kv["hold_probability_ci95"].split())
    assert lo <= rows[0, 2] <= hi
    # apply_best: the best pose went out on /grasp/object_pose
    applied = listener.wait_for(topics.OBJECT_POSE, procs=[node])[-1]
    assert np.allclose(_pose_matrix(applied.pose), T, atol=1e-9)


def test_second_request_refused_while_planning_and_other_callbacks_served(start_node, listener):
    node = start_node("grasp_planner_node", *BOX, "budget:=600", "robust_top:=5")
    client = listener.create_client(Trigger, "/grasp_planner_node/plan")
    assert client.wait_for_service(timeout_sec=30.0)
    time.sleep(MATCH_SETTLE_S)  # the server's side of the match (see _call)
    first = client.call_async(Trigger.Request())
    deadline = time.monotonic() + 30
    while "planning box" not in node.log():
        assert time.monotonic() < deadline and node.alive(), node.log()[-2000:]
        time.sleep(0.02)
    t0 = time.monotonic()
    # the same client (two clients of one service in one process may see each other's responses:
    # both number their first request 1)
    fut = client.call_async(Trigger.Request())
    deadline = time.monotonic() + 30
    while not fut.done():
        assert time.monotonic() < deadline, "the second request was not answered"
        time.sleep(0.02)
    second = fut.result()
    assert not second.success and "already running" in second.message
    req = GetParameters.Request(names=["budget"])
    got = _call(listener, "/grasp_planner_node/get_parameters", GetParameters, req, timeout=30.0)
    assert got.values[0].integer_value == 600
    answered = time.monotonic() - t0
    assert not first.done(), f"the plan ended before the other requests were served ({answered:.2f} s)"
    deadline = time.monotonic() + 180
    while not first.done():
        assert time.monotonic() < deadline and node.alive(), node.log()[-2000:]
        time.sleep(0.05)
    assert first.result().success, first.result().message
    listener.destroy(client)


def _set(listener, name: str, value):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    return _call(listener, "/grasp_planner_node/set_parameters", SetParameters, req, timeout=30.0).results[0]


def test_a_bad_start_up_parameter_stops_the_node_with_one_line(start_node):
    node = start_node("grasp_planner_node", "budget:=0")
    assert node.proc.wait(60) == 2, node.log()[-2000:]
    assert "grasp_planner_node: error: parameter budget must be >= 1, got 0" in node.log()
    assert "Traceback" not in node.log()


def test_bad_run_time_parameters_are_refused_with_the_reason_and_good_ones_apply(start_node, listener):
    node = start_node("grasp_planner_node", *BOX, "budget:=20", "top:=3", "robust_top:=1", "robust_samples:=3")
    for name, value, why in (("sigma_mu", math.nan, "finite"), ("budget", 0, ">= 1"), ("rank", "bogus", "one of"),
                             ("mu", -0.1, ">= 0"), ("gravity_direction", [0.0, 0.0, 0.0], "non-zero"),
                             ("mode", "bogus", "one of"), ("fatigue_free_fraction", 1.5, "<= 1"),
                             ("plan_on_start", True, "read-only"), ("hand_config", "/tmp/x.yaml", "read-only"),
                             ("shape", "sphere", "owned by /contact_node")):
        r = _set(listener, name, value)
        assert not r.successful and name in r.reason + name and why in r.reason, (name, r.reason)
    assert node.alive()
    # a good value applies to the next plan: its evaluations follow the budget
    assert _set(listener, "budget", 30).successful
    res = _call(listener, "/grasp_planner_node/plan", Trigger, Trigger.Request(), timeout=120.0)
    assert res.message.startswith("box: 30 poses + "), res.message
    assert node.alive()


def test_the_planner_follows_contact_nodes_object(start_node, listener):
    """The object is set once, on contact_node; the planner (started with the default cup) plans it."""
    start_node("contact_node", "shape:=box", "size:=[0.05,0.09,0.05]")
    planner = start_node("grasp_planner_node", "budget:=40", "top:=3", "robust_top:=1", "robust_samples:=3")
    deadline = time.monotonic() + 30
    while "object from /contact_node" not in planner.log():
        assert time.monotonic() < deadline and planner.alive(), planner.log()[-2000:]
        time.sleep(0.05)
    res = _call(listener, "/grasp_planner_node/plan", Trigger, Trigger.Request(), timeout=120.0)
    assert res.message.startswith("box: 40 poses"), res.message
    assert res.success, res.message


def _plan_async(listener):
    client = listener.create_client(Trigger, "/grasp_planner_node/plan")
    assert client.wait_for_service(timeout_sec=30.0)
    time.sleep(MATCH_SETTLE_S)  # the server's side of the match (see _call)
    return client, client.call_async(Trigger.Request())


def _wait_done(fut, node, timeout: float) -> float:
    t0 = time.monotonic()
    while not fut.done():
        assert time.monotonic() - t0 < timeout and node.alive(), node.log()[-2000:]
        time.sleep(0.02)
    return time.monotonic() - t0


def test_cancel_ends_a_running_plan_with_the_best_so_far(start_node, listener):
    # a budget that would take hours: only ~/cancel can end this plan within the test
    node = start_node("grasp_planner_node", *BOX, "budget:=100000", "top:=4", "robust_top:=2", "robust_samples:=5")
    none = _call(listener, "/grasp_planner_node/cancel", Trigger, Trigger.Request(), timeout=30.0)
    assert not none.success and none.message == "no plan is running"
    client, fut = _plan_async(listener)
    deadline = time.monotonic() + 30
    while "planning box" not in node.log():
        assert time.monotonic() < deadline and node.alive(), node.log()[-2000:]
        time.sleep(0.02)
    time.sleep(2.0)  # some evaluations
    res = _call(listener, "/grasp_planner_node/cancel", Trigger, Trigger.Request(), timeout=30.0)
    assert res.success and "cancelling" in res.message, res.message
    _wait_done(fut, node, 60.0)
    msg = fut.result().message
    assert "stopped (cancelled) after " in msg and " of 100000 evaluations" in msg, msg
    done = int(msg.split("stopped (cancelled) after ")[1].split(" ")[0])
    assert 0 < done < 100000 and msg.startswith(f"box: {done} poses + "), msg
    # the best so far is published like any plan's
    listener.subscribe(topics.PLAN_POSES, PoseArray, latched=True)
    poses = listener.wait_for(topics.PLAN_POSES, procs=[node])[-1]
    assert 1 <= len(poses.poses) <= 4
    # the next plan is not cancelled by the last ~/cancel
    assert _set(listener, "budget", 20).successful
    res = _call(listener, "/grasp_planner_node/plan", Trigger, Trigger.Request(), timeout=120.0)
    assert res.message.startswith("box: 20 poses + ") and "stopped" not in res.message, res.message
    assert node.alive()
    listener.destroy(client)


def test_plan_timeout_bounds_a_plan_and_bad_values_are_refused(start_node, listener):
    node = start_node("grasp_planner_node", *BOX, "budget:=100000", "top:=3", "robust_top:=1", "robust_samples:=3",
                      "plan_timeout_s:=2.0")
    for value, why in ((-1.0, ">= 0"), (math.nan, "finite"), (1e9, "<= 86400")):
        r = _set(listener, "plan_timeout_s", value)
        assert not r.successful and why in r.reason, (value, r.reason)
    client, fut = _plan_async(listener)
    took = _wait_done(fut, node, 60.0)
    msg = fut.result().message
    assert "stopped (timed out after 2 s) after " in msg, msg
    assert 2.0 <= took < 30.0, took
    listener.destroy(client)
    assert node.alive()


def test_a_negative_plan_timeout_stops_the_node_at_start_up(start_node):
    node = start_node("grasp_planner_node", "plan_timeout_s:=-1.0")
    assert node.proc.wait(60) == 2, node.log()[-2000:]
    assert "parameter plan_timeout_s must be >= 0" in node.log()
