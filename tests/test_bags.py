"""The bag core (no rclpy): write rosbag2 MCAP / sqlite3 bags, read them back, salvage a crash."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.reader import read_ros2_messages
from rosbags.rosbag2 import Reader

from handgrasp_ros import topics
from handgrasp_ros.bags import BagReader, BagWriter, default_qos, is_latched, message_definition, salvage_mcap
from handgrasp_ros.bags.typedefs import typestore
from handgrasp_ros.exceptions import BagError, HandgraspError

JOINTS = [f"j{i}" for i in range(14)]


def _cdr(msgtype: str, **fields) -> bytes:
    store = typestore()
    cls = store.types[msgtype]
    return bytes(store.serialize_cdr(cls(**fields), msgtype))


def _joint_state(i: int) -> bytes:
    import numpy as np

    store = typestore()
    T = store.types
    stamp = T["builtin_interfaces/msg/Time"](sec=i, nanosec=7)
    header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="palm")
    msg = T["sensor_msgs/msg/JointState"](header=header, name=JOINTS, position=np.arange(14.0) * i,
                                         velocity=np.zeros(0), effort=np.zeros(0))
    return bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def write_sample_bag(path: Path, n: int = 50, storage: str = "mcap", dt_ns: int = 10_000_000,
                     chunk_bytes: int = 64 * 1024) -> dict[str, list[bytes]]:
    """A bag with n JointStates, n Float64s (interleaved, dt apart) and one latched String."""
    sent: dict[str, list[bytes]] = {topics.JOINT_STATES: [], topics.FOLD: [], topics.ROBOT_DESCRIPTION: []}
    t0 = 1_700_000_000_000_000_000
    with BagWriter(path, storage=storage, chunk_bytes=chunk_bytes) as w:
        w.add_topic(topics.JOINT_STATES, "sensor_msgs/msg/JointState", [default_qos()])
        w.add_topic(topics.FOLD, "std_msgs/msg/Float64", [default_qos()])
        w.add_topic(topics.ROBOT_DESCRIPTION, "std_msgs/msg/String", [default_qos(latched=True)])
        desc = _cdr("std_msgs/msg/String", data="<robot name='raptor'/>")
        w.write(topics.ROBOT_DESCRIPTION, t0, desc)
        sent[topics.ROBOT_DESCRIPTION].append(desc)
        for i in range(n):
            js, fold = _joint_state(i), _cdr("std_msgs/msg/Float64", data=i / n)
            w.write(topics.JOINT_STATES, t0 + i * dt_ns, js)
            w.write(topics.FOLD, t0 + i * dt_ns + 1, fold)
            sent[topics.JOINT_STATES].append(js)
            sent[topics.FOLD].append(fold)
    return sent


def test_bag_error_is_a_handgrasp_error():
    assert issubclass(BagError, HandgraspError)


def test_every_suite_type_has_a_definition():
    for msgtype in set(topics.TOPIC_TYPES.values()) | {"rosgraph_msgs/msg/Clock"}:
        msgdef, rihs = message_definition(msgtype)
        assert msgdef and rihs.startswith("RIHS01_")
    with pytest.raises(BagError, match="nosuch_msgs/msg/Thing"):
        message_definition("nosuch_msgs/msg/Thing")


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_write_read_round_trip(tmp_path, storage):
    sent = write_sample_bag(tmp_path / "bag", storage=storage)
    meta = (tmp_path / "bag" / "metadata.yaml").read_text()
    assert "version: 9" in meta and f"storage_identifier: {storage}" in meta
    with BagReader(tmp_path / "bag") as r:
        assert r.topics[topics.JOINT_STATES].msgtype == "sensor_msgs/msg/JointState"
        assert r.topics[topics.JOINT_STATES].count == 50
        assert is_latched(r.topics[topics.ROBOT_DESCRIPTION].qos)
        assert not is_latched(r.topics[topics.FOLD].qos)
        got: dict[str, list[bytes]] = {}
        times = []
        for m in r.messages():
            got.setdefault(m.topic, []).append(m.data)
            times.append(m.log_time_ns)
        assert times == sorted(times)
    assert got == sent
    with BagReader(tmp_path / "bag") as r:
        assert [m.topic for m in r.messages([topics.FOLD])] == [topics.FOLD] * 50


def test_mcap_reads_independently(tmp_path):
    write_sample_bag(tmp_path / "bag")
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    msgs = list(read_ros2_messages(str(mcap)))
    js = [m.ros_msg for m in msgs if m.channel.topic == topics.JOINT_STATES]
    assert len(js) == 50 and list(js[3].name) == JOINTS and list(js[3].position) == [3.0 * k for k in range(14)]
    assert js[3].header.stamp.sec == 3 and js[3].header.frame_id == "palm"
    assert [m.ros_msg.data for m in msgs if m.channel.topic == topics.ROBOT_DESCRIPTION] == ["<robot name='raptor'/>"]
    # and rosbags' own reader on the bare file, with the QoS metadata ros2 bag play expects
    with Reader(tmp_path / "bag") as r:
        qos = {c.topic: c.ext.offered_qos_profiles for c in r.connections}
        assert qos[topics.ROBOT_DESCRIPTION][0].durability.name == "TRANSIENT_LOCAL"


def test_small_chunks_survive_truncation(tmp_path):
    write_sample_bag(tmp_path / "bag", n=400, chunk_bytes=4096)
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    full, complete = salvage_mcap(tmp_path / "bag")
    assert complete and len(full) == 801
    data = mcap.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.7)])
    part, complete = salvage_mcap(cut)
    assert not complete and 0.5 * 801 < len(part) < 801
    assert [m.data for m in part] == [m.data for m in full[: len(part)]]
    # the mcap library itself (streaming, file order), decoding with mcap-ros2, up to the truncated end
    decoded = []
    with open(cut, "rb") as f:
        with pytest.raises(McapError):
            for m in read_ros2_messages(NonSeekingReader(f, decoder_factories=[DecoderFactory()]), log_time_order=False):
                decoded.append(m)
    assert len(decoded) == len(part)
    js = [m.ros_msg for m in decoded if m.channel.topic == topics.JOINT_STATES]
    assert list(js[-1].position) == [float(len(js) - 1) * k for k in range(14)]


def test_missing_truncated_corrupt_bags_raise_one_bag_error(tmp_path):
    with pytest.raises(BagError, match="does not exist"):
        BagReader(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="cannot read bag"):
        BagReader(tmp_path / "empty")
    write_sample_bag(tmp_path / "bag")
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError) as e:
        with BagReader(tmp_path / "bag") as r:
            list(r.messages())
    assert "\n" not in str(e.value)
    mcap.write_bytes(b"\x00" * len(data))
    with pytest.raises(BagError):
        with BagReader(tmp_path / "bag") as r:
            list(r.messages())
    (tmp_path / "bag" / "metadata.yaml").write_text("not: [valid")
    with pytest.raises(BagError):
        BagReader(tmp_path / "bag")


def test_writer_refuses_to_overwrite_and_unknown_topics(tmp_path):
    (tmp_path / "bag").mkdir()
    with pytest.raises(BagError, match="exists already"):
        BagWriter(tmp_path / "bag")
    with BagWriter(tmp_path / "b2") as w:
        with pytest.raises(BagError, match="not added"):
            w.write("/x", 1, b"")
        with pytest.raises(BagError, match="unknown message type"):
            w.add_topic("/x", "nosuch_msgs/msg/Thing")


def test_since_first_drops_only_latched_leftovers(tmp_path):
    """A latched message from before the replay is ignored; an output of the first input that
    reached the recorder before the input itself (logged earlier) is still compared."""
    from handgrasp_ros.bags.compare import compare_bags

    t0 = 1_700_000_000_000_000_000

    def bag(path: Path, early_fold: bool, leftover: str) -> Path:
        with BagWriter(path) as w:
            w.add_topic(topics.JOINT_STATES, "sensor_msgs/msg/JointState", [default_qos()])
            w.add_topic(topics.FOLD, "std_msgs/msg/Float64", [default_qos()])
            w.add_topic(topics.ROBOT_DESCRIPTION, "std_msgs/msg/String", [default_qos(latched=True)])
            w.write(topics.ROBOT_DESCRIPTION, t0 - 2_000_000_000, _cdr("std_msgs/msg/String", data=leftover))
            if early_fold:  # the fold of input 0 logged 2 ms before joint state 0
                w.write(topics.FOLD, t0 - 2_000_000, _cdr("std_msgs/msg/Float64", data=0.0))
            for i in range(5):
                w.write(topics.JOINT_STATES, t0 + i * 10_000_000, _joint_state(i))
                if i or not early_fold:
                    w.write(topics.FOLD, t0 + i * 10_000_000 + 1, _cdr("std_msgs/msg/Float64", data=i / 5))
        return path

    expected = bag(tmp_path / "expected", early_fold=False, leftover="a")
    actual = bag(tmp_path / "actual", early_fold=True, leftover="b")  # another leftover
    report = compare_bags(actual, expected, since_first=topics.JOINT_STATES)
    assert report.equal, report.lines()
    assert report.counts[topics.FOLD] == (5, 5) and report.counts[topics.ROBOT_DESCRIPTION] == (0, 0)
    # without since_first the differing leftovers are compared (and differ)
    assert not compare_bags(actual, expected).equal


def test_salvage_cli_rewrites_a_cut_recording_as_a_finalised_bag(tmp_path, capsys):
    """A recording cut mid-file (what SIGKILL leaves): the CLI writes every complete message to a new
    bag that rosbags' indexed reader opens, with the types and the offered QoS as recorded."""
    from handgrasp_ros.bags.salvage import main as salvage_main

    write_sample_bag(tmp_path / "bag", n=400, chunk_bytes=4096)
    cut_dir = tmp_path / "killed"
    cut_dir.mkdir()
    data = next((tmp_path / "bag").glob("*.mcap")).read_bytes()
    (cut_dir / "killed_0.mcap").write_bytes(data[: int(len(data) * 0.6)])
    with pytest.raises(BagError):  # no metadata.yaml: indexed readers refuse it
        BagReader(cut_dir)
    part, _ = salvage_mcap(cut_dir)
    assert salvage_main([str(cut_dir)]) == 0
    out = tmp_path / "killed_salvaged"
    line = capsys.readouterr().out
    assert f"salvage: {len(part)} messages on" in line and "last partial chunk is lost" in line
    assert (out / "metadata.yaml").exists()
    with BagReader(out) as r:
        got = list(r.messages())
        assert r.topics[topics.JOINT_STATES].msgtype == "sensor_msgs/msg/JointState"
        assert is_latched(r.topics[topics.ROBOT_DESCRIPTION].qos)
    assert [(m.topic, m.log_time_ns, m.data) for m in got] == \
        sorted([(m.topic, m.log_time_ns, m.data) for m in part], key=lambda x: x[1])
    assert salvage_main([str(cut_dir)]) == 2  # the output exists: never overwritten
    assert "exists already" in capsys.readouterr().err
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    assert salvage_main([str(tmp_path / "junk.mcap"), str(tmp_path / "j")]) == 2
