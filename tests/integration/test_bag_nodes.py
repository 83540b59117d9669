"""bag_recorder and bag_player built by colcon and run as their own processes."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.reader import read_ros2_messages
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Header, String

from handgrasp_ros import topics
from handgrasp_ros.bags import BagReader, BagWriter, default_qos, salvage_mcap
from handgrasp_ros.bags.typedefs import typestore
from handgrasp_ros.exceptions import BagError
from tests.test_bags import JOINTS, write_sample_bag

LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
T_VALUE, T_JS, T_LATCHED = "/test/value", "/test/js", "/test/latched"


def params_file(tmp_path: Path, node: str, **params) -> Path:
    path = tmp_path / f"{node}.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": params}}))
    return path


def signal_and_wait(proc, sig: int, timeout: float = 15.0) -> int:
    os.killpg(proc.proc.pid, sig)
    return proc.proc.wait(timeout)


def _record_session(tmp_path, start_node, listener, repo, n_value=200, n_js=100, **extra):
    """Start cable_node and a recorder, publish test messages; returns (recorder, bag, sent)."""
    bag = tmp_path / "rec"
    cable = start_node("cable_node", "rate_hz:=50.0")
    rec_topics = [T_VALUE, T_JS, T_LATCHED, topics.JOINT_STATES, topics.FOLD, topics.ROBOT_DESCRIPTION]
    rec_types = ["std_msgs/msg/Float64", "", "", "", "", ""]  # "" = TOPIC_TYPES or discovered
    rec = start_node("bag_recorder", params_file=params_file(
        tmp_path, "bag_recorder", output=str(bag), topics=rec_topics, types=rec_types, discovery_period=0.2, **extra))
    latched = listener.create_publisher(String, T_LATCHED, LATCHED_QOS)
    latched.publish(String(data="latched before the recorder saw it"))
    pub_v = listener.publisher(T_VALUE, Float64)
    pub_js = listener.publisher(T_JS, JointState)
    listener.wait_for_subscribers(T_VALUE, T_JS, timeout=20)  # discovered type: subscribed after our publisher appeared
    deadline = time.monotonic() + 10
    while latched.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.02)
    values = [0.001 * i for i in range(n_value)]
    positions = [np.arange(14.0) * 0.01 * i for i in range(n_js)]
    for i in range(max(n_value, n_js)):
        if i < n_value:
            pub_v.publish(Float64(data=values[i]))
        if i < n_js:
            m = JointState(name=JOINTS, position=positions[i].tolist())
            m.header.stamp.sec, m.header.frame_id = i, "palm"
            pub_js.publish(m)
        time.sleep(0.001)
    # cable_node's latched /robot_description reaches the recorder once its reader has matched
    # cable_node's writer: wait for the recorder to say so, then a little. (The listener's view of
    # the graph was not enough: it still showed the previous test's cable_node and recorder, of
    # the same names, and under load the description was missing from the bag, 4 runs in 6.)
    deadline = time.monotonic() + 20
    while f"matched 1 publisher(s) on {topics.ROBOT_DESCRIPTION}" not in rec.log():
        assert rec.alive() and time.monotonic() < deadline, rec.log()
        time.sleep(0.05)
    time.sleep(1.0)
    assert rec.alive(), rec.log()
    return rec, cable, bag, {"values": values, "positions": positions, "latched": latched}


def _check_bag_contents(bag: Path, sent, repo) -> dict[str, int]:
    store = typestore()
    with BagReader(bag) as r:
        counts = {t: i.count for t, i in r.topics.items()}
        msgs: dict[str, list] = {}
        for m in r.messages():
            msgs.setdefault(m.topic, []).append(store.deserialize_cdr(m.data, m.msgtype))
    assert [m.data for m in msgs[T_VALUE]] == sent["values"]
    assert len(msgs[T_JS]) == len(sent["positions"])
    for m, p in zip(msgs[T_JS], sent["positions"]):
        assert list(m.name) == JOINTS and np.array_equal(m.position, p) and m.header.frame_id == "palm"
    assert [m.data for m in msgs[T_LATCHED]] == ["latched before the recorder saw it"]
    assert msgs[topics.ROBOT_DESCRIPTION][-1].data == (repo / "urdf" / "raptor_hand.urdf").read_text()
    assert len(msgs[topics.JOINT_STATES]) > 5 and len(msgs[topics.JOINT_STATES][0].name) == 14
    # independently: mcap + mcap-ros2-support on the .mcap file
    mcap = next(bag.glob("*.mcap"))
    dec: dict[str, list] = {}
    for m in read_ros2_messages(str(mcap)):
        dec.setdefault(m.channel.topic, []).append(m)
    assert [m.ros_msg.data for m in dec[T_VALUE]] == sent["values"]
    assert [list(m.ros_msg.position) for m in dec[T_JS]] == [p.tolist() for p in sent["positions"]]
    assert {t: len(v) for t, v in dec.items()} == counts
    times = [m.log_time_ns for m in dec[T_VALUE]]
    assert times == sorted(times) and abs(times[0] / 1e9 - time.time()) < 120  # receive time, epoch ns
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    by_topic = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert by_topic[T_LATCHED]["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"
    assert by_topic[T_JS]["topic_metadata"]["type"] == "sensor_msgs/msg/JointState"
    return counts


def test_recorder_sigint_finalises_every_message(tmp_path, start_node, listener, repo):
    rec, cable, bag, sent = _record_session(tmp_path, start_node, listener, repo)
    assert signal_and_wait(rec, signal.SIGINT) == 0, rec.log()
    counts = _check_bag_contents(bag, sent, repo)
    log = rec.log()
    assert f"wrote {sum(counts.values())} messages" in log and f"{T_VALUE} 200" in log
    listener.destroy(sent["latched"])


def test_recorder_sigterm_finalises_too(tmp_path, start_node, listener, repo):
    rec, cable, bag, sent = _record_session(tmp_path, start_node, listener, repo, n_value=50, n_js=30)
    assert signal_and_wait(rec, signal.SIGTERM) == 0, rec.log()
    _check_bag_contents(bag, sent, repo)
    listener.destroy(sent["latched"])


def test_recorder_sigkill_leaves_a_readable_mcap(tmp_path, start_node, listener, repo, capsys):
    bag = tmp_path / "killed"
    rec = start_node("bag_recorder", params_file=params_file(
        tmp_path, "bag_recorder", output=str(bag), topics=[T_JS], types=["sensor_msgs/msg/JointState"],
        flush_interval=0.2, chunk_kib=16))
    pub = listener.publisher(T_JS, JointState)
    listener.wait_for_subscribers(T_JS, timeout=20)
    n = 1000
    for i in range(n):
        pub.publish(JointState(name=JOINTS, position=[float(i)] * 14))
        time.sleep(0.002)
    time.sleep(0.1)  # shorter than the flush interval: the tail chunk is likely still in memory
    assert signal_and_wait(rec, signal.SIGKILL) == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError):
        BagReader(bag)  # not finalised: indexed readers refuse it
    msgs, complete = salvage_mcap(bag)
    store = typestore()
    got = [store.deserialize_cdr(m.data, m.msgtype).position[0] for m in msgs]
    assert got == [float(i) for i in range(len(got))]  # a prefix, in order, nothing garbled
    # independently with mcap + mcap-ros2-support, streaming, tolerating the cut end
    decoded = []
    with open(next(bag.glob("*.mcap")), "rb") as f:
        try:
            for m in read_ros2_messages(NonSeekingReader(f, decoder_factories=[DecoderFactory()]),
                                        log_time_order=False):
                decoded.append(m.ros_msg.position[0])
        except McapError:
            pass
    assert decoded == got
    with capsys.disabled():
        print(f"\n[SIGKILL] {len(got)}/{n} messages survived (file complete: {complete})")
    assert len(got) >= 0.8 * n


# ---------------------------------------------------------------- player


def _interarrival_test_bag(tmp_path: Path, storage: str = "mcap") -> tuple[Path, dict]:
    bag = tmp_path / f"play_{storage}"
    return bag, write_sample_bag(bag, n=50, storage=storage, dt_ns=20_000_000)  # 1 s of 50 Hz


def _play_and_collect(start_node, listener, tmp_path, bag, subscribe, count_topic, n_expected, timeout=20, **params):
    for topic, cls, latched in subscribe:
        listener.subscribe(topic, cls, latched=latched)
    player = start_node("bag_player", params_file=params_file(
        tmp_path, "bag_player", bag=str(bag), wait_for_subscribers=1, **params), wait=False)
    listener.wait_for(count_topic, lambda m: len(m) >= n_expected, timeout=timeout)
    assert player.proc.wait(20) == 0, player.log()
    # when the player published each message (DDS source timestamps, s): the player's pacing,
    # not when this process got to run (under load it took a bunch of messages at once)
    return player, listener.publish_times(count_topic)


@pytest.mark.parametrize("rate", [1.0, 10.0])
def test_player_timing_and_contents(tmp_path, start_node, listener, rate):
    bag, sent = _interarrival_test_bag(tmp_path)
    subs = [(topics.JOINT_STATES, JointState, False), (topics.FOLD, Float64, False),
            (topics.ROBOT_DESCRIPTION, String, True)]
    player, arrivals = _play_and_collect(start_node, listener, tmp_path, bag, subs, topics.JOINT_STATES, 50, rate=rate)
    js = listener.get(topics.JOINT_STATES)
    listener.wait_for(topics.FOLD, lambda m: len(m) >= 50)  # its own topic: its callbacks may come later
    assert len(js) == 50 and len(listener.get(topics.FOLD)) == 50
    for i, m in enumerate(js):
        assert list(m.name) == JOINTS and list(m.position) == [float(i * k) for k in range(14)]
        assert m.header.stamp.sec == i
    assert [m.data for m in listener.get(topics.FOLD)] == [i / 50 for i in range(50)]
    assert listener.get(topics.ROBOT_DESCRIPTION)[-1].data == "<robot name='raptor'/>"
    span = arrivals[-1] - arrivals[0]
    expected = 49 * 0.020 / rate
    assert span == pytest.approx(expected, rel=0.1, abs=0.02)
    gaps = np.diff(arrivals)
    assert np.median(gaps) == pytest.approx(0.020 / rate, rel=0.25, abs=0.0015)
    log = player.log()
    assert "published 101 messages" in log and "achieved rate factor" in log
    for t, *_ in subs:
        listener.unsubscribe(t)


def test_player_filter_remap_and_clock(tmp_path, start_node, listener):
    bag, sent = _interarrival_test_bag(tmp_path)
    listener.subscribe(topics.JOINT_STATES, JointState)
    subs = [("/replayed/fold", Float64, False), ("/clock", Clock, False)]
    player, _ = _play_and_collect(start_node, listener, tmp_path, bag, subs, "/replayed/fold", 50, rate=5.0,
                                  topics=[topics.FOLD], remap=[f"{topics.FOLD}:=/replayed/fold"], clock=True)
    assert [m.data for m in listener.get("/replayed/fold")] == [i / 50 for i in range(50)]
    assert listener.get(topics.JOINT_STATES) == []  # filtered out
    clock = [m.clock.sec * 10**9 + m.clock.nanosec for m in listener.get("/clock")]
    t0 = 1_700_000_000_000_000_000
    assert clock == [t0 + i * 20_000_000 + 1 for i in range(50)]
    for t in (topics.JOINT_STATES, "/replayed/fold", "/clock"):
        listener.unsubscribe(t)


def test_player_reads_sqlite3_bags(tmp_path, start_node, listener):
    bag, sent = _interarrival_test_bag(tmp_path, storage="sqlite3")
    subs = [(topics.JOINT_STATES, JointState, False), (topics.FOLD, Float64, False),
            (topics.ROBOT_DESCRIPTION, String, True)]
    _play_and_collect(start_node, listener, tmp_path, bag, subs, topics.FOLD, 50, rate=0.0)
    assert [m.data for m in listener.get(topics.FOLD)] == [i / 50 for i in range(50)]
    listener.wait_for(topics.JOINT_STATES, lambda m: len(m) >= 50)
    assert len(listener.get(topics.JOINT_STATES)) == 50
    for t, *_ in subs:
        listener.unsubscribe(t)


def test_player_skips_unknown_types_with_a_warning(tmp_path, start_node, listener):
    bag = tmp_path / "tf"
    store = typestore()
    T = store.types
    with BagWriter(bag) as w:
        w.add_topic("/tf", "tf2_msgs/msg/TFMessage", [default_qos()])  # in the typestore, not a wheel here
        w.add_topic(topics.FOLD, "std_msgs/msg/Float64", [default_qos()])
        for i in range(5):
            w.write("/tf", 10 + i, bytes(store.serialize_cdr(T["tf2_msgs/msg/TFMessage"](transforms=[]),
                                                                "tf2_msgs/msg/TFMessage")))
            w.write(topics.FOLD, 11 + i, bytes(store.serialize_cdr(T["std_msgs/msg/Float64"](data=i), "std_msgs/msg/Float64")))
    player, _ = _play_and_collect(start_node, listener, tmp_path, bag, [(topics.FOLD, Float64, False)],
                                  topics.FOLD, 5)
    assert [m.data for m in listener.get(topics.FOLD)] == [0.0, 1.0, 2.0, 3.0, 4.0]
    log = player.log()
    assert "skipping topic /tf: type tf2_msgs/msg/TFMessage is not importable" in log
    listener.unsubscribe(topics.FOLD)


def _error_lines(log: str) -> list[str]:
    return [line for line in log.splitlines() if "error" in line.lower()]


def test_player_missing_and_corrupt_bags_fail_cleanly(tmp_path, start_node):
    player = start_node("bag_player", params_file=params_file(tmp_path, "bag_player", bag=str(tmp_path / "nope")))
    assert player.proc.wait(20) == 2
    log = player.log()
    assert "Traceback" not in log and _error_lines(log) == [f"bag_player: error: bag {tmp_path / 'nope'} does not exist"]

    bag, _ = _interarrival_test_bag(tmp_path)
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    for name, content in (("truncated", data[: len(data) // 2]), ("corrupt", data[:100] + b"\xff" * (len(data) - 100))):
        mcap.write_bytes(content)
        player = start_node("bag_player", params_file=params_file(tmp_path, "bag_player", bag=str(bag)))
        assert player.proc.wait(20) == 2, (name, player.log())
        log = player.log()
        lines = _error_lines(log)
        assert "Traceback" not in log and len(lines) == 1 and lines[0].startswith("bag_player: error:"), (name, log)


def test_player_default_start_loses_nothing_and_does_not_wait_for_unheard_topics(tmp_path, start_node, listener):
    """Default parameters: the first joint states reach a subscriber (the player waits for it to
    match) and a topic nobody subscribes to (/hand/fold here) does not hold up the start."""
    bag, _ = _interarrival_test_bag(tmp_path)
    listener.subscribe(topics.JOINT_STATES, JointState)
    player = start_node("bag_player", params_file=params_file(tmp_path, "bag_player", bag=str(bag)), wait=False)
    js = listener.wait_for(topics.JOINT_STATES, lambda m: len(m) >= 50, timeout=30, procs=[])
    assert player.proc.wait(20) == 0, player.log()
    assert [m.header.stamp.sec for m in listener.get(topics.JOINT_STATES)] == list(range(50))
    assert len(js) == 50
    # It started because every subscriber was matched, not because wait_timeout (10 s) ran out
    # (the player's own account: a wall-clock bound included its start-up, 12 s at a load of 25).
    log = player.log()
    assert "none on /hand/fold" in log and "playing anyway" not in log, log
    listener.unsubscribe(topics.JOINT_STATES)


def test_player_says_when_it_cannot_reach_the_rate(tmp_path, start_node, listener):
    """rate 5 on a 50 Hz bag is never exceeded, and reached (within 5 %, no warning) unless the
    player says it could not (on an overloaded machine it reached 2.74 and said so); a rate the
    player cannot reach (200,000: 10 M messages/s) is logged with the rate it reached."""
    bag, _ = _interarrival_test_bag(tmp_path)
    subs = [(topics.JOINT_STATES, JointState, False), (topics.FOLD, Float64, False)]
    player, _ = _play_and_collect(start_node, listener, tmp_path, bag, subs, topics.JOINT_STATES, 50, rate=5.0)
    log = player.log()
    achieved = float(log.split("achieved rate factor ")[1].split()[0])
    assert achieved <= 5.0 * 1.05, log  # paced: not faster than asked
    if achieved < 5.0 * 0.95:
        assert "cannot play this bag at rate 5: reached" in log, log
    else:
        assert "cannot play" not in log, log
    assert "(asked 5;" in log
    listener.clear()
    player, _ = _play_and_collect(start_node, listener, tmp_path, bag, subs, topics.JOINT_STATES, 50, rate=200000.0)
    log = player.log()
    achieved = float(log.split("achieved rate factor ")[1].split()[0])
    assert achieved < 0.95 * 200000.0 and "cannot play this bag at rate 200000: reached" in log, log
    assert len(listener.get(topics.JOINT_STATES)) == 50  # slower, never incomplete
    for t, *_ in subs:
        listener.unsubscribe(t)


def test_recorder_keeps_what_a_subscriber_of_the_same_run_gets(tmp_path, start_node, listener):
    """Three suite-like streams (reliable, KEEP_LAST 100 publishers, as the nodes') at 1 kHz each for
    1 s: the bag holds every message this process's own subscriber received, in order."""
    bag = tmp_path / "same_run"
    names = [f"/test/stream{i}" for i in range(3)]
    rec = start_node("bag_recorder", params_file=params_file(
        tmp_path, "bag_recorder", output=str(bag), topics=names, types=["sensor_msgs/msg/JointState"] * 3))
    for t in names:
        listener.subscribe(t, JointState, depth=10000)
    pubs = [listener.publisher(t, JointState, depth=100) for t in names]
    listener.wait_for_subscribers(*names, timeout=20)
    deadline = time.monotonic() + 10
    while any(p.get_subscription_count() < 2 for p in pubs):  # the recorder and this process
        assert time.monotonic() < deadline
        time.sleep(0.02)
    for _ in range(20):  # warm-up: both sides of every data path matched (a reader may lag its writer)
        for p in pubs:
            p.publish(JointState(name=JOINTS, position=[0.0] * 14, header=Header(frame_id="warm-up")))
        time.sleep(0.05)
    time.sleep(0.5)
    for t in names:
        listener.clear(t)
    n = 1000
    t0 = time.monotonic()
    for i in range(n):
        while time.monotonic() < t0 + i / 1000.0:
            time.sleep(0.0002)
        for p in pubs:
            m = JointState(name=JOINTS, position=[float(i)] * 14)
            m.header.stamp.sec = i
            p.publish(m)
    for t in names:
        listener.wait_for(t, lambda m: len(m) >= n, timeout=30)
    time.sleep(0.5)
    assert signal_and_wait(rec, signal.SIGINT) == 0, rec.log()
    store = typestore()
    with BagReader(bag) as r:
        got = {t: [h.stamp.sec for m in r.messages({t})
                   if (h := store.deserialize_cdr(m.data, m.msgtype).header).frame_id != "warm-up"] for t in names}
    for t in names:
        received = [m.header.stamp.sec for m in listener.get(t)]
        assert received == list(range(n))
        assert got[t] == received, (t, len(got[t]), sorted(set(received) - set(got[t]))[:40])
        listener.unsubscribe(t)


def test_recorder_stopped_for_seconds_gets_the_missed_messages_again(tmp_path, start_node, listener):
    """The recorder's process is stopped (SIGSTOP) for 4 s while cable_node publishes joint states
    at 100 Hz: its DDS threads take nothing meanwhile, so most of those samples are not delivered
    to it. After SIGCONT the publisher sends again what the recorder reports missing, from its
    history: with the suite's 1,000-deep stream history all ~400 are still there (with the former
    100, 701 of 799 were lost in 8 s, and reported lost by the middleware). The bag holds every
    joint state this process received while the recorder was stopped, and nothing was reported
    lost. The recording starts once the recorder logs its reader's match with cable_node."""
    bag = tmp_path / "stopped"
    start_node("cable_node", "rate_hz:=100.0")
    rec = start_node("bag_recorder", params_file=params_file(
        tmp_path, "bag_recorder", output=str(bag), topics=[topics.JOINT_STATES]))
    listener.subscribe(topics.JOINT_STATES, JointState, depth=10000)
    deadline = time.monotonic() + 20
    while f"matched 1 publisher(s) on {topics.JOINT_STATES}" not in rec.log():
        assert time.monotonic() < deadline, rec.log()
        time.sleep(0.05)
    listener.wait_for(topics.JOINT_STATES, lambda m: len(m) >= 50, timeout=20)
    time.sleep(0.5)  # the writer's side of the recorder's data path matched too

    def stamps() -> list[tuple[int, int]]:
        return [(m.header.stamp.sec, m.header.stamp.nanosec) for m in listener.get(topics.JOINT_STATES)]

    os.killpg(rec.proc.pid, signal.SIGSTOP)
    before = len(stamps())
    try:
        time.sleep(4.0)
        during = stamps()[before:]
    finally:
        os.killpg(rec.proc.pid, signal.SIGCONT)
    time.sleep(3.0)  # the missed samples are sent again
    assert signal_and_wait(rec, signal.SIGINT, timeout=30) == 0, rec.log()
    store = typestore()
    with BagReader(bag) as r:
        in_bag = {(h.stamp.sec, h.stamp.nanosec) for m in r.messages({topics.JOINT_STATES})
                  for h in [store.deserialize_cdr(m.data, m.msgtype).header]}
    assert len(during) >= 250, len(during)  # 100 Hz for 4 s (> the former 100-deep history), slack for load
    missing = sorted(set(during) - in_bag)
    assert not missing, (len(missing), len(during), missing[:5], rec.log()[-1500:])
    assert "lost before the recorder took them" not in rec.log()
    listener.unsubscribe(topics.JOINT_STATES)
