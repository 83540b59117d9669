"""bag_player: replay a rosbag2 bag (MCAP or sqlite3) as real ROS topics, at the recorded timing.

Parameters: ``bag`` (bag folder, or a .mcap / .db3 file), ``rate`` (time factor, 1.0; 0 or
>= 1e6 = as fast as possible), ``loop`` (bool), ``topics`` (only these; empty = all),
``remap`` (``"from:=to"`` entries), ``clock`` (bool: publish rosgraph_msgs/Clock on /clock
with each message's bag time, for nodes with use_sim_time), ``wait_for_subscribers`` (start
once every topic has at least this many matched subscribers; 0 = at once),
``wait_timeout`` (seconds, 10; then play anyway, with a warning), ``exit_when_done`` (bool,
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
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from handgrasp_ros.bags import BagReader, is_latched
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.msg_types import message_class
from handgrasp_ros.nodes.stop_signal import stop_on_signals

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


class BagPlayer(Node):
    def __init__(self) -> None:
        super().__init__("bag_player")
        self.declare_parameter("bag", "")
        self.declare_parameter("rate", 1.0)
        self.declare_parameter("loop", False)
        self.declare_parameter("topics", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("remap", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("clock", False)
        self.declare_parameter("wait_for_subscribers", 0)
        self.declare_parameter("wait_timeout", 10.0)
        self.declare_parameter("exit_when_done", True)
        self.declare_parameter("validate", True)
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
        if self.min_subs <= 0:
            return
        deadline = time.monotonic() + self.wait_timeout
        while not stop.is_set():
            short = [t for t, p in self.pubs.items() if p.get_subscription_count() < self.min_subs]
            if not short:
                stop.wait(MATCH_SETTLE_S)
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
        self.get_logger().info(
            f"bag_player: published {stats.published} messages in {stats.wall_ns / 1e9:.3f} s wall time, "
            f"achieved rate factor {stats.achieved_rate:.3g} ({per})"
            + (f"; dropped {stats.dropped} undecodable" if stats.dropped else ""))


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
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
