"""bag_player: replay a rosbag2 bag (MCAP or sqlite3) as real ROS topics, at the recorded timing.

Parameters: ``bag`` (bag folder, or a .mcap / .db3 file), ``rate`` (time factor, 1.0; 0 or
>= 1e6 = as fast as possible), ``loop`` (bool), ``topics`` (only these; empty = all),
``remap`` (``"from:=to"`` entries), ``clock`` (bool: publish rosgraph_msgs/Clock on /clock
with each message's bag time, for nodes with use_sim_time), ``wait_for_subscribers`` (N, 1:
start once every topic has at least N matched subscribers, or, after ``discovery_time``
(seconds, 3.0: long enough for DDS discovery on a loaded machine), once every subscriber the ROS
graph shows on a topic is matched and at least one topic has one, so that topics nobody
listens to do not hold up the start; 0 = at once, and messages published before a
subscriber matched are lost), ``wait_timeout`` (seconds, 10; then play anyway, with a
warning), ``exit_when_done`` (bool,
true; false keeps the publishers, and so latched topics, alive until SIGINT), ``validate``
(bool, true: a message whose bytes are not valid CDR of its type is dropped, logged once per
topic and counted, instead of published: an undecodable sample was seen to stall a Fast DDS
reader in another process for good).

Messages are published as the recorded CDR bytes (``Publisher.publish(bytes)`` is rcl's
serialized publish in Jazzy rclpy): exact and cheaper than deserialising; the message class
is still imported from the type name to create the publisher, so a type that is not
importable here is skipped with a warning naming topic and type. Each message is sent at
``start + (t - t_first) / rate`` on the monotonic clock. Publishers use the recorded offered
QoS durability (transient local when the recording publisher offered it). A missing,
truncated or corrupt bag: one error line, exit code 2.

The achieved rate factor (bag time played / wall time) is logged at the end; when it falls
short of ``rate`` by more than 5 % (the player cannot publish the bag's messages that fast:
each costs a read, a CDR check with ``validate`` and a publish, ~0.1 ms, more for large
messages) a warning says so, with the message rate reached. Messages are never skipped to
keep up: a replay is complete, only slower.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import rclpy
from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from handgrasp_ros.bags import BagReader, is_latched
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.node_main import init_ros
from handgrasp_ros.nodes.parameters import Param, ParameterSet
from handgrasp_ros.nodes.stop_signal import stop_on_signals
from handgrasp_ros.ros.msg_types import message_class

#: A rate factor at or above this (or <= 0) means "as fast as possible".
AS_FAST_AS_POSSIBLE = 1e6
_ONE_S = 1_000_000_000
#: Seconds to wait after the subscribers are seen, for them to match our writers too.
MATCH_SETTLE_S = 0.5


def parse_remaps(entries: list[str]) -> dict[str, str]:
    """``["/a:=/b", ...]`` -> ``{"/a": "/b"}``; raises ``HandgraspError`` on a malformed entry."""
    out: dict[str, str] = {}
    for e in entries:
        src, sep, dst = e.partition(":=")
        if not sep or not src.strip() or not dst.strip():
            raise HandgraspError(f"parameter remap entry {e!r} is not 'from:=to'")
        out[src.strip()] = dst.strip()
    return out


@dataclass
class PlayStats:
    published: int = 0
    dropped: int = 0
    per_topic: dict[str, int] = field(default_factory=dict)
    wall_ns: int = 0
    bag_ns: int = 0

    @property
    def achieved_rate(self) -> float:
        return self.bag_ns / self.wall_ns if self.wall_ns > 0 else float("inf")


def _string_array(node: Node, name: str) -> list[str]:
    """A STRING_ARRAY parameter declared without default: [] when not given."""
    try:
        return [str(v) for v in node.get_parameter(name).value or []]
    except ParameterUninitializedException:
        return []


_PLAYBACK = "the bag is opened and its playback scheduled at start-up: restart the player"

#: bag_player's parameters: all read at start-up (read-only at run time), checked there.
PARAMETERS = (
    Param("bag", "", "bag folder (or .mcap / .db3 file) to play", read_only=_PLAYBACK),
    Param("rate", 1.0, "playback speed factor (<= 0 or >= 1000: as fast as possible)", low=-1.0, high=1e6,
          read_only=_PLAYBACK),
    Param("loop", False, "play the bag again and again", read_only=_PLAYBACK),
    Param("topics", Parameter.Type.STRING_ARRAY, "topics to play (not given: all)", read_only=_PLAYBACK),
    Param("remap", Parameter.Type.STRING_ARRAY, "remaps 'from:=to' of played topics", read_only=_PLAYBACK),
    Param("clock", False, "also publish /clock from the bag's time", read_only=_PLAYBACK),
    Param("wait_for_subscribers", 1, "subscribers to wait for on every played topic before playing (after "
          "discovery_time: only on the topics someone subscribes to)", low=0, high=1000, read_only=_PLAYBACK),
    Param("wait_timeout", 10.0, "longest wait for them, s", low=0.0, high=3600.0, read_only=_PLAYBACK),
    Param("discovery_time", 3.0, "time given to discovery before topics nobody subscribes to stop holding the "
          "start, s", low=0.0, high=3600.0, read_only=_PLAYBACK),
    Param("exit_when_done", True, "exit once the bag is played", read_only=_PLAYBACK),
    Param("validate", True, "check messages against the suite's rules before publishing", read_only=_PLAYBACK),
)


class BagPlayer(Node):
    def __init__(self) -> None:
        super().__init__("bag_player")
        self.params = ParameterSet(self, PARAMETERS)
        path = str(self.get_parameter("bag").value)
        if not path:
            raise HandgraspError("parameter bag is empty: give the bag folder (or .mcap / .db3 file) to play")
        rate = float(self.get_parameter("rate").value)
        self.fastest = rate <= 0 or rate >= AS_FAST_AS_POSSIBLE
        self.rate = 1.0 if self.fastest else rate
        self.loop = bool(self.get_parameter("loop").value)
        self.exit_when_done = bool(self.get_parameter("exit_when_done").value)
        self.min_subs = int(self.get_parameter("wait_for_subscribers").value)
        self.wait_timeout = float(self.get_parameter("wait_timeout").value)
        self.discovery_time = float(self.get_parameter("discovery_time").value)
        if not (self.min_subs >= 0 and self.wait_timeout >= 0 and self.discovery_time >= 0):
            raise HandgraspError("parameters wait_for_subscribers, wait_timeout and discovery_time must be >= 0, got "
                                 f"{self.min_subs}, {self.wait_timeout}, {self.discovery_time}")
        wanted = set(_string_array(self, "topics"))
        remaps = parse_remaps(_string_array(self, "remap"))
        self.reader = BagReader(path)
        missing = sorted(wanted - set(self.reader.topics))
        if missing:
            self.get_logger().warning(f"topics not in bag {path}: {', '.join(missing)}")
        self.pubs: dict[str, object] = {}
        self.classes: dict[str, type] = {}
        self.validate = bool(self.get_parameter("validate").value)
        self.bad = BadInputLog(self.get_logger())
        for name, info in sorted(self.reader.topics.items()):
            if wanted and name not in wanted:
                continue
            cls = message_class(info.msgtype)
            if cls is None:
                self.get_logger().warning(f"skipping topic {name}: type {info.msgtype} is not importable")
                continue
            latched = is_latched(info.qos)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST, depth=1 if latched else 1000,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
            self.pubs[name] = self.create_publisher(cls, remaps.get(name, name), qos)
            self.classes[name] = cls
        self.clock_pub = (self.create_publisher(Clock, "/clock", QoSProfile(depth=100))
                          if self.get_parameter("clock").value else None)
        self.get_logger().info(
            f"bag_player: {path}: {self.reader.message_count} messages, "
            f"{(self.reader.end_ns - self.reader.start_ns) / 1e9:.3f} s; playing {len(self.pubs)} topics at "
            + ("full speed" if self.fastest else f"rate {self.rate:g}") + (", looping" if self.loop else ""))

    def wait_for_subscribers(self, stop) -> None:
        """Wait for ``wait_for_subscribers`` subscribers per topic, then :data:`MATCH_SETTLE_S`:
        our writer seeing a reader does not mean that reader has matched our writer yet (DDS
        discovers the two directions independently), and a reliable volatile reader drops the
        samples of a writer it has not matched (the first message of a replay was lost so)."""
        if self.min_subs <= 0 or not self.pubs:
            return
        writers = dict(self.pubs)
        if self.clock_pub is not None:  # /clock's first messages matter as much as the topics'
            writers["/clock"] = self.clock_pub
        t0 = time.monotonic()
        deadline = t0 + self.wait_timeout
        while not stop.is_set():
            matched = {t: p.get_subscription_count() for t, p in writers.items()}
            short = [t for t, n in matched.items() if n < self.min_subs]
            if not short:
                stop.wait(MATCH_SETTLE_S)
                return
            if (time.monotonic() - t0 >= self.discovery_time and any(matched.values())
                    and all(matched[t] >= self.count_subscribers(writers[t].topic_name) for t in short)):
                self.get_logger().info(f"playing: every subscriber on the graph is matched; none on {', '.join(short)}")
                return
            if time.monotonic() > deadline:
                self.get_logger().warning(
                    f"after {self.wait_timeout:g} s fewer than {self.min_subs} subscribers on {', '.join(short)}; playing anyway")
                return
            time.sleep(0.01)

    def play(self, stop) -> PlayStats:
        """Publish the bag (once, or until stopped when looping); returns the statistics."""
        stats = PlayStats(per_topic={t: 0 for t in self.pubs})
        topics = set(self.pubs)
        t_wall0 = time.monotonic_ns()
        offset = 0  # bag ns already played by earlier loops
        first = last = None
        span = max(self.reader.end_ns - self.reader.start_ns, 0)
        while not stop.is_set():
            for msg in self.reader.messages(topics):
                if stop.is_set():
                    break
                if first is None:
                    first = msg.log_time_ns
                bag_t = offset + msg.log_time_ns - first
                if not self.fastest:
                    due = t_wall0 + int(bag_t / self.rate)
                    while (wait := due - time.monotonic_ns()) > 0:
                        if stop.wait(min(wait, 100_000_000) / 1e9):
                            break
                if self.clock_pub is not None:
                    self.clock_pub.publish(Clock(clock=Time(sec=msg.log_time_ns // _ONE_S,
                                                            nanosec=msg.log_time_ns % _ONE_S)))
                if self.validate and not self._decodes(msg):
                    stats.dropped += 1
                    continue
                self.pubs[msg.topic].publish(msg.data)
                stats.published += 1
                stats.per_topic[msg.topic] += 1
                last = bag_t
            if not self.loop or first is None:
                break
            offset += span + 10_000_000  # a loop restarts 10 ms after the bag's last message
        stats.wall_ns = time.monotonic_ns() - t_wall0
        stats.bag_ns = last or 0
        return stats

    def _decodes(self, msg) -> bool:
        """Whether a message's bytes are valid CDR of its type (garbage can stall a DDS reader)."""
        try:
            deserialize_message(msg.data, self.classes[msg.topic])
            return True
        except Exception as e:  # noqa: BLE001 - the rmw raises several types for bad CDR
            self.bad.drop(f"undecodable {msg.topic}", f"a message on {msg.topic} is not valid CDR of "
                                                      f"{self.reader.topics[msg.topic].msgtype}: {e}")
            return False

    def settle(self, timeout: float = 2.0) -> None:
        """Wait until reliable subscribers acknowledged everything (so an exit loses nothing)."""
        for pub in list(self.pubs.values()) + ([self.clock_pub] if self.clock_pub else []):
            pub.wait_for_all_acked(Duration(seconds=timeout))

    def report(self, stats: PlayStats) -> None:
        per = ", ".join(f"{t} {n}" for t, n in sorted(stats.per_topic.items()))
        asked = "full speed" if self.fastest else f"{self.rate:g}"
        self.get_logger().info(
            f"bag_player: published {stats.published} messages in {stats.wall_ns / 1e9:.3f} s wall time, "
            f"achieved rate factor {stats.achieved_rate:.3g} (asked {asked}; {per})"
            + (f"; dropped {stats.dropped} undecodable" if stats.dropped else ""))
        if not self.fastest and stats.bag_ns > 0 and stats.achieved_rate < 0.95 * self.rate:
            per_s = stats.published / max(stats.wall_ns / 1e9, 1e-9)
            self.get_logger().warning(
                f"bag_player: cannot play this bag at rate {self.rate:g}: reached {stats.achieved_rate:.3g} "
                f"({per_s:.0f} messages/s, {1e6 / max(per_s, 1e-9):.0f} us each; validate:=false skips the CDR check)")


def main(args: list[str] | None = None) -> int:
    try:
        init_ros(args)
    except HandgraspError as e:
        print(f"bag_player: error: {e}", file=sys.stderr)
        return 2
    stop = stop_on_signals()
    node = None
    try:
        node = BagPlayer()
        node.wait_for_subscribers(stop)
        stats = node.play(stop)
        node.settle()
        node.report(stats)
        if not node.exit_when_done:
            while not stop.is_set():
                rclpy.spin_once(node, timeout_sec=0.1)
        return 0
    except HandgraspError as e:  # BagError included: one line, no traceback
        print(f"bag_player: error: {e}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.reader.close()
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
