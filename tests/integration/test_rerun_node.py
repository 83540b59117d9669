"""rerun_node from the colcon install, recording what cable_node publishes; the .rrd reads back."""

from __future__ import annotations

import re
import socket
import time
import urllib.request

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

pytest.importorskip("datafusion")

from handgrasp_ros import topics  # noqa: E402
from handgrasp_ros.hand.cable import CableModel  # noqa: E402
from handgrasp_ros.viz import entity_paths, read_rrd, rows  # noqa: E402


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_rerun_node_records_cable_node(start_node, listener, kin, tmp_path):
    rrd = tmp_path / "live.rrd"
    listener.subscribe(topics.JOINT_STATES, JointState)
    # log_rate_hz above the 100 Hz input: this test checks every recorded frame against its input.
    rerun = start_node("rerun_node", f"save:={rrd}", "log_rate_hz:=1000.0", "shape:=cylinder", "radius:=0.03", "length:=0.1",
                       "position:=[0.09, 0.0, -0.06]")
    # Let the recorder come up before the ramp starts, so it sees the hand move.
    deadline = time.monotonic() + 20
    while "writing" not in rerun.log():
        assert rerun.alive(), rerun.log()[-3000:]
        assert time.monotonic() < deadline, "rerun_node did not start"
        time.sleep(0.05)
    # cable_node holds the hand open until rerun_node has matched it (its latched
    # /robot_description arrived: discovery between two fresh processes took up to ~5 s under
    # load here, longer than a built-in ramp), then the test closes the hand over 2 s.
    cable = start_node("cable_node", "rate_hz:=100.0")
    deadline = time.monotonic() + 30
    while "/robot_description received" not in rerun.log():
        assert rerun.alive() and cable.alive(), rerun.log()[-3000:] + cable.log()[-3000:]
        assert time.monotonic() < deadline, "rerun_node did not match cable_node"
        time.sleep(0.05)
    pub = listener.publisher(topics.WRIST_ANGLE, Float64)
    listener.wait_for_subscribers(topics.WRIST_ANGLE)  # also lets rerun_node match the joint states
    wrist_full = CableModel(kin.config).wrist_angle_for_fold(1.0)
    for i in range(201):
        pub.publish(Float64(data=wrist_full * i / 200))
        time.sleep(0.01)
    closed = kin.angles_from_folds(1.0)
    listener.wait_for(topics.JOINT_STATES, lambda m: len(m) >= 150 and np.allclose(m[-1].position, closed),
                      timeout=30, procs=[cable, rerun])
    time.sleep(0.5)
    assert rerun.stop(timeout=30) == 0, rerun.log()[-3000:]
    cable.stop()
    assert rrd.stat().st_size > 0
    # rrd_footer false (default): no footer, whose chunk manifest Rerun's file sink would keep in
    # memory until exit (the node grew by ~18 MB per minute at 100 Hz with it)
    assert b"RRF2FOOT" not in rrd.read_bytes()[-64:] and "without a chunk manifest footer" in rerun.log()

    sent = {_stamp_ns(m): kin.angles_from_named(list(m.name), list(m.position)) for m in listener.get(topics.JOINT_STATES)}
    df = read_rrd(rrd)
    paths = entity_paths(df)
    tips = dict(rows(df, "hand/fingertips", "Points3D", "positions"))
    diag = (f"{len(tips)} fingertip rows {min(tips, default=0)}..{max(tips, default=0)}, {len(sent)} sent "
            f"{min(sent, default=0)}..{max(sent, default=0)}\n{rerun.log()[-2000:]}")
    assert {"hand/fingertips", "hand/palm", "hand/index_distal", "plots/fold", "plots/fold/index", "object"} <= paths, diag
    common = sorted(set(tips) & set(sent))
    assert len(common) >= 100, (len(tips), len(sent), len(common))
    for t in common:
        np.testing.assert_allclose(tips[t], kin.fingertip_positions(sent[t]), atol=1e-6)
    # The ramp closes the hand: the recorded index fold goes from open, through the ramp, to closed.
    folds = [v[0] for _, v in rows(df, "plots/fold/index", "Scalars", "scalars")]
    assert min(folds) == pytest.approx(0.0) and max(folds) == pytest.approx(1.0), diag
    assert len({round(f, 6) for f in folds if 0.05 < f < 0.95}) >= 20, diag
    assert "/robot_description received" in rerun.log()
    assert len(rows(df, "plots/fold", "Scalars", "scalars")) >= 100
    verts = rows(df, "object", "Mesh3D", "vertex_positions")[0][1]
    assert verts[:, 2].max() == pytest.approx(0.05, abs=1e-6)
    tr = rows(df, "object", "Transform3D", "translation")[0][1]
    np.testing.assert_allclose(tr.reshape(3), [0.09, 0.0, -0.06], atol=1e-7)


def test_rerun_node_serves_a_local_web_viewer(start_node):
    node = start_node("rerun_node", "grpc_port:=0", "web_port:=0")
    deadline = time.monotonic() + 30
    while not (m := re.search(r"web viewer at (http://127\.0\.0\.1:(\d+)\S*)", node.log())):
        assert node.alive(), node.log()[-3000:]
        assert time.monotonic() < deadline, node.log()[-3000:]
        time.sleep(0.1)
    url, port = m.group(1), int(m.group(2))
    with urllib.request.urlopen(url, timeout=10) as r:
        assert r.status == 200
    # Bound to localhost only: the port is not reachable on another local address.
    try:
        other = socket.gethostbyname(socket.gethostname())
    except OSError:
        other = "127.0.0.1"
    if not other.startswith("127."):
        with pytest.raises(OSError):
            socket.create_connection((other, port), timeout=1).close()
    assert node.stop(timeout=30) == 0
    # the viewer stops with the node (its binary, a child of the rerun command, had outlived it)
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", port), timeout=1).close()


def test_rerun_node_logs_grasp_topics(start_node, listener, kin, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import PointCloud2
    from std_msgs.msg import Float64

    from handgrasp_ros.contacts.contact import Contact
    from handgrasp_ros.ros.contact_cloud import contacts_to_cloud
    from handgrasp_ros.viz import FORCE_SCALE_M_PER_N
    from handgrasp_ros.viz.rrd_reader import text_rows

    rrd = tmp_path / "grasp.rrd"
    node = start_node("rerun_node", f"save:={rrd}", "log_rate_hz:=1000.0")  # no thinning of this test's messages
    cs = [Contact(point=np.array([0.1, 0.0, -0.03]), normal=np.array([0.0, 0.0, 1.0]), finger="index", link="index_distal"),
          Contact(point=np.array([0.07, 0.03, -0.07]), normal=np.array([0.6, 0.0, 0.8]), finger="thumb", link="thumb_distal")]
    pubs = {t: listener.publisher(t, ty) for t, ty in (
        (topics.CONTACTS, PointCloud2), (topics.finger_wrench("index"), WrenchStamped),
        (topics.WRENCH_NET, WrenchStamped), (topics.CABLE_TENSION, Float64), (topics.VERDICT, DiagnosticArray))}
    listener.wait_for_subscribers(*pubs, timeout=20)
    stamp = listener.node.get_clock().now().to_msg()
    t_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
    bad = WrenchStamped()
    bad.header.stamp = stamp
    bad.wrench.force.x = float("nan")
    # First the handshake: a bad net wrench, dropped and logged once, published until the node
    # says so. A message published before the node's reader has matched this process's writer is
    # lost (our side's match does not mean theirs; under load the contacts of this test were lost
    # twice). The endpoints of one process are announced together, so once one of the node's
    # readers has matched ours, in practice the others have too.
    deadline = time.monotonic() + 15
    while "dropped net wrench" not in node.log():
        assert time.monotonic() < deadline, node.log()[-3000:]
        pubs[topics.WRENCH_NET].publish(bad)
        time.sleep(0.2)
    # twice, 0.3 s apart, the same stamp (the recording holds one time point)
    for _ in range(2):
        pubs[topics.CONTACTS].publish(contacts_to_cloud(cs, kin.link_names, stamp))
        time.sleep(0.3)  # the wrench arrow is anchored at the contacts received before it
    w = WrenchStamped()
    w.header.stamp = stamp
    w.wrench.force.z = 2.0
    pubs[topics.finger_wrench("index")].publish(w)
    pubs[topics.WRENCH_NET].publish(w)
    pubs[topics.CABLE_TENSION].publish(Float64(data=12.5))
    d = DiagnosticArray()
    d.header.stamp = stamp
    d.status = [DiagnosticStatus(level=DiagnosticStatus.WARN, name="grasp", message="holds; no force closure",
                                 values=[KeyValue(key="contacts", value="2"),
                                         KeyValue(key="normal_force_index_N", value="1.5"),
                                         KeyValue(key="normal_force_thumb_N", value="0.75")])]
    pubs[topics.VERDICT].publish(d)
    time.sleep(0.5)
    assert node.stop(timeout=30) == 0, node.log()[-3000:]
    assert node.log().count("dropped net wrench") == 1

    df = read_rrd(rrd)
    P = np.array([c.point for c in cs])
    got = dict(rows(df, "grasp/contacts", "Points3D", "positions"))
    assert t_ns in got, (t_ns, sorted(got), node.log()[-3000:])
    np.testing.assert_allclose(got[t_ns], P, atol=1e-6)
    vec = dict(rows(df, "grasp/forces", "Arrows3D", "vectors"))[t_ns]
    org = dict(rows(df, "grasp/forces", "Arrows3D", "origins"))[t_ns]
    np.testing.assert_allclose(vec, [[0.0, 0.0, 2.0 * FORCE_SCALE_M_PER_N]], atol=1e-7)
    np.testing.assert_allclose(org + vec, P[:1], atol=1e-6)
    # The normal forces are the verdict's (one definition, grasp.finger_wrenches), not a projection
    # of the finger wrench (2 N along the index contact's normal) recomputed by the node.
    assert dict(rows(df, "plots/normal_force/index", "Scalars", "scalars"))[t_ns][0] == pytest.approx(1.5)
    assert dict(rows(df, "plots/normal_force/thumb", "Scalars", "scalars"))[t_ns][0] == pytest.approx(0.75)
    net = dict(rows(df, "grasp/net_force", "Arrows3D", "vectors"))
    assert list(net) == [t_ns]
    assert [v[0] for _, v in rows(df, "plots/cable_tension", "Scalars", "scalars")] == [12.5]
    (tv, text), = text_rows(df, "grasp/verdict")
    assert tv == t_ns and "WARN" in text and "no force closure" in text and "| contacts | 2 |" in text
    assert "grasp/cones" in entity_paths(df)


def test_log_rate_hz_thins_each_stream_and_changes_at_run_time(start_node, listener, tmp_path):
    """At 10 Hz a 100 Hz stream is logged at most 10 times a second, the newest message of the
    burst is logged, and every message not logged is counted (logged + thinned = sent); set to
    1000 Hz at run time, every later message is logged."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    from handgrasp_ros.nodes.rerun_node import SAVE_WRITE_PERIOD_S
    from handgrasp_ros.tools.service_call import call_until_answered

    rrd = tmp_path / "thinned.rrd"
    node = start_node("rerun_node", f"save:={rrd}", "log_rate_hz:=1000.0")
    pub = listener.publisher(topics.CABLE_TENSION, Float64)
    listener.wait_for_subscribers(topics.CABLE_TENSION, timeout=20)
    client = listener.create_client(SetParameters, "/rerun_node/set_parameters")

    def set_rate(hz: float) -> None:
        req = SetParameters.Request(parameters=[Parameter("log_rate_hz", value=hz).to_parameter_msg()])
        assert call_until_answered(client, req, 30.0).results[0].successful

    # Warm-up at 20 Hz, every one logged at 1000 Hz: our writer can match the node's reader before
    # that reader matches our writer, and a volatile reader drops what comes from a writer it does
    # not know yet, also a few after the first it takes (69 of a burst lost, then 5 more, on fresh
    # clones under a full test run); the burst comes once both have matched.
    n_warm = 40
    for i in range(n_warm):
        pub.publish(Float64(data=-1.0 - i))
        time.sleep(0.05)
    assert client.wait_for_service(timeout_sec=30.0)
    set_rate(10.0)
    n_fast = 300
    for i in range(1, n_fast + 1):
        pub.publish(Float64(data=float(i)))
        time.sleep(0.01)
    # the last one waits out the period, then the writer logs it at its next pass (every
    # SAVE_WRITE_PERIOD_S when only saving); a message taken before that would skip it
    time.sleep(SAVE_WRITE_PERIOD_S + 0.5)
    try:
        set_rate(1000.0)
    finally:
        listener.destroy(client)
    n_slow = 30
    for i in range(n_slow):
        pub.publish(Float64(data=1000.0 + i))
        time.sleep(0.05)
    time.sleep(0.5)
    assert node.stop(timeout=30) == 0, node.log()[-3000:]

    logged = rows(read_rrd(rrd), "plots/cable_tension", "Scalars", "scalars")
    t = np.array([t for t, _ in logged], dtype=float) * 1e-9
    v = [float(x[0]) for _, x in logged]
    warm = [vi for vi in v if vi < 0.0]
    fast = [(ti, vi) for ti, vi in zip(t, v) if 0.0 < vi <= n_fast]
    slow = [vi for vi in v if vi >= 1000.0]
    m = re.search(r"thinned to log_rate_hz \{([^}]*)\}", node.log())
    assert m, node.log()[-3000:]
    thinned = dict(re.findall(r"'([^']+)': (\d+)", m.group(1)))
    diag = f"{len(fast)} logged of {n_fast}, thinned {thinned}, values {v}"
    assert [vi for _, vi in fast] == sorted({vi for _, vi in fast}), diag  # in order, none twice
    assert fast[-1][1] == n_fast, diag  # the newest of the burst
    span = fast[-1][0] - fast[0][0]
    assert 3 <= len(fast) <= span / 0.1 + 2, (span, diag)  # ~2 s at 10 Hz, not 100 Hz
    assert slow == [1000.0 + i for i in range(n_slow)], diag  # 1000 Hz from the change on: every one
    # after the warm-up every burst message arrives, logged or counted as thinned. The counter
    # is one per stream, so it also holds warm-up messages the node took back to back (a loaded
    # machine delivers a backlog within 1 ms: -6..-9 thinned after -5, seen in CI): those are
    # among the warm-up messages not logged, never more.
    assert warm and warm == sorted(warm, reverse=True), diag
    thinned_warm = int(thinned.get("cable tension", 0)) - (n_fast - len(fast))
    assert 0 <= thinned_warm <= n_warm - len(warm), (thinned_warm, diag)
