"""bag_recorder: record suite topics (or any topics) into a rosbag2 MCAP bag.

Parameters: ``output`` (bag folder, default ``bags/handgrasp_<date>``; never overwritten),
``topics`` (default: every topic of ``topics.TOPIC_TYPES``), ``types`` (optional, parallel to
``topics``; an empty entry means "from TOPIC_TYPES, else discovered on the graph"),
``storage`` (mcap | sqlite3), ``chunk_kib`` (MCAP chunk size, 64), ``flush_interval``
(seconds, 0.5: a chunk is written at least this often, so a SIGKILL loses at most that much),
``discovery_period`` (seconds between looks for topics whose type is not yet known, and for
changes of each topic's matched publishers, logged as ``matched N publisher(s) on <topic>``).

Messages are taken from raw subscriptions (the CDR bytes as sent, no re-serialisation); the
log time is the middleware's receive time (ns since the epoch). A message waking the executor
starts a sweep that takes what waits on every subscription (at most every 5 ms, see
:meth:`BagRecorder._sweep`); the callbacks only queue each message, and a writer thread
serialises it into the bag (MCAP chunks, file flushes), so a slow disk or a chunk being written
never holds up taking messages from DDS.

What the recorder can still miss: a sample the transport did not deliver to it (its receive
thread was not scheduled in time, e.g. shared-memory buffers reused under load) is sent again
only when the writer learns of the gap, and only if the writer still holds it. The suite's
stream publishers keep 1,000 samples (``nodes/qos.py`` ``STREAM``) for that reason (with 100,
a 300 Hz pipeline lost 8-1,265 of ~25,000 messages per 10 s run to the recorder at load ~10
while a subscriber of the same run got them all; with 1,000, none). Such losses are reported by
the middleware (``message_lost`` events): the recorder counts them per topic, logs the first of
each topic and the totals at exit. Latched topics (topics.LATCHED,
or any publisher offering transient local) are subscribed transient local. The offered QoS of
the publishers seen at a topic's first message is stored with it. SIGINT or SIGTERM: take every
message still queued, finalise the bag (summary, metadata.yaml), log one line per topic.
"""

from __future__ import annotations

import queue
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from handgrasp_ros import topics as suite
from handgrasp_ros.bags import BagWriter, make_qos, message_definition
from handgrasp_ros.exceptions import BagError, HandgraspError
from handgrasp_ros.nodes.node_main import drain_until_quiet, run_node
from handgrasp_ros.nodes.parameters import Param, ParameterSet
from handgrasp_ros.ros.msg_types import message_class, qos_numbers

#: Subscriber queue: deep enough that a burst at kHz rates waits in DDS rather than being dropped.
QUEUE_DEPTH = 10000
#: Messages taken from one subscription per sweep (:meth:`BagRecorder._sweep`).
BURST = 500
#: A sweep of every subscription at most this often, s: a wake-up of the executor takes what
#: arrived on every topic meanwhile (5 ms: 200 wake-ups/s at most, ~25 messages each at 300 Hz).
SWEEP_PERIOD_S = 0.005


def default_output() -> str:
    return f"bags/handgrasp_{datetime.now():%Y%m%d_%H%M%S}"


def _string_array(node: Node, name: str) -> list[str]:
    """A STRING_ARRAY parameter declared without default: [] when not given."""
    try:
        return [str(v) for v in node.get_parameter(name).value or []]
    except ParameterUninitializedException:
        return []


_RECORDING = "the bag is opened and the topics subscribed at start-up: restart the recorder"

#: bag_recorder's parameters: all read at start-up (read-only at run time), checked there.
PARAMETERS = (
    Param("output", "", "bag folder to write; empty: bags/handgrasp_<date>_<time>", read_only=_RECORDING),
    Param("topics", sorted(suite.TOPIC_TYPES), "topics to record (default: every topic of the suite)",
          read_only=_RECORDING),
    Param("types", Parameter.Type.STRING_ARRAY, "message type per topic (not given / empty: discovered)",
          read_only=_RECORDING),
    Param("storage", "mcap", "bag storage", choices=("mcap", "sqlite3"), read_only=_RECORDING),
    Param("chunk_kib", 64, "MCAP chunk size, KiB", low=1, high=1 << 20, read_only=_RECORDING),
    Param("flush_interval", 0.5, "longest time a message stays unwritten, s", low=0.0, high=60.0, low_open=True,
          read_only=_RECORDING),
    Param("discovery_period", 0.5, "how often topics still without a publisher are looked up, s", low=0.0,
          high=60.0, low_open=True, read_only=_RECORDING),
)


class BagRecorder(Node):
    def __init__(self) -> None:
        super().__init__("bag_recorder")
        self.params = ParameterSet(self, PARAMETERS)
        wanted = [str(t) for t in self.get_parameter("topics").value]
        types = _string_array(self, "types")
        if types and len(types) != len(wanted):
            raise HandgraspError(f"parameter types has {len(types)} entries but topics has {len(wanted)}: "
                                 "give one type per topic (empty = automatic) or none")
        flush = float(self.get_parameter("flush_interval").value)
        chunk = int(self.get_parameter("chunk_kib").value)
        if not (flush > 0 and chunk > 0):
            raise HandgraspError(f"flush_interval and chunk_kib must be > 0, got {flush}, {chunk}")
        self.output = Path(self.get_parameter("output").value or default_output())
        self.writer = BagWriter(self.output, storage=str(self.get_parameter("storage").value),
                                chunk_bytes=chunk * 1024, flush_interval=flush)
        self.received = 0
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._registered: set[str] = set()
        self._write_error: BaseException | None = None
        self._flush_interval = flush
        self._writer_thread = threading.Thread(target=self._write_loop, name="bag_writer", daemon=True)
        self._writer_thread.start()
        self._subs: dict[str, tuple[object, str]] = {}  # topic -> (subscription, type)
        self._last_sweep = 0.0
        self._pending: dict[str, str] = {}  # topic -> explicit type or "" (discover)
        self._skipped: set[str] = set()
        #: topic -> messages the middleware reported lost to this recorder (rmw message_lost events)
        self.lost: dict[str, int] = {}
        for i, topic in enumerate(wanted):
            msgtype = (types[i] if types else "") or suite.TOPIC_TYPES.get(topic, "")
            self._pending[topic] = msgtype
        #: topic -> publishers matched with the recorder's reader (as last logged)
        self._matched: dict[str, int] = {}
        self._subscribe_pending()
        self.create_timer(float(self.get_parameter("discovery_period").value), self._graph_tick)
        self.get_logger().info(f"bag_recorder: recording {len(wanted)} topics to {self.output}"
                               + (f" ({len(self._pending)} waiting for a publisher to tell their type)"
                                  if self._pending else ""))

    def _graph_tick(self) -> None:
        self._subscribe_pending()
        self._report_matches()

    def _report_matches(self) -> None:
        """Log a topic's matched publishers when their number changes: a program that starts a
        recording can wait for ``matched N publisher(s) on <topic>`` before it publishes (messages
        sent before the reader matched the writer are not in the bag)."""
        for topic, (sub, _) in self._subs.items():
            n = sub.get_publisher_count()
            if n != self._matched.get(topic, 0):
                self._matched[topic] = n
                self.get_logger().info(f"bag_recorder: matched {n} publisher(s) on {topic}")

    def _subscribe_pending(self) -> None:
        if not self._pending:
            return
        graph = dict(self.get_topic_names_and_types())
        for topic, msgtype in list(self._pending.items()):
            if not msgtype:
                found = graph.get(topic)
                if not found:
                    continue  # nobody publishes it yet
                msgtype = found[0]
            del self._pending[topic]
            self._subscribe(topic, msgtype)

    def _subscribe(self, topic: str, msgtype: str) -> None:
        cls = message_class(msgtype)
        if cls is None:
            self.get_logger().warning(f"not recording {topic}: type {msgtype} is not importable")
            return
        try:
            message_definition(msgtype)
        except BagError as e:
            self.get_logger().warning(f"not recording {topic}: {e}")
            return
        offered = [i.qos_profile for i in self.get_publishers_info_by_topic(topic)]
        latched = topic in suite.LATCHED or any(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
        best_effort = bool(offered) and all(q.reliability == ReliabilityPolicy.BEST_EFFORT for q in offered)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=QUEUE_DEPTH,
            reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)

        def on_message(data: bytes, info: dict, topic: str = topic, msgtype: str = msgtype) -> None:
            self._record(topic, msgtype, data, info)
            self._sweep()

        def on_lost(status, topic: str = topic) -> None:
            first = topic not in self.lost
            self.lost[topic] = self.lost.get(topic, 0) + int(status.total_count_change)
            if first:
                self.get_logger().warning(f"bag_recorder: the middleware reports {status.total_count_change} "
                                          f"message(s) of {topic} lost before the recorder took them "
                                          "(counted; the total is in the summary at exit)")

        sub = self.create_subscription(
            cls, topic, on_message, qos, raw=True, event_callbacks=SubscriptionEventCallbacks(message_lost=on_lost))
        self._subs[topic] = (sub, msgtype)

    def _sweep(self) -> None:
        """After a message woke the executor: take what waits on *every* subscription (up to
        :data:`BURST` each), at most every :data:`SWEEP_PERIOD_S` (it first sleeps out the rest
        of the period, so the messages of all topics arriving meanwhile are taken in one go).

        rclpy's executor takes one message per wait, and each wait rebuilds a wait set of every
        subscription and event of the node (~31 topics, ~120 entities): at the suite's 300 Hz
        (~5,000 messages/s into the recorder) that was a wake-up per message or two. One sweep
        per period costs one wait and a take per topic whatever the rate: measured in the
        pipeline at 300 Hz, side by side in one run (load ~10 on 2 cores), 54 % -> 22 % of a core
        for the recorder's Python thread."""
        if SWEEP_PERIOD_S > 0:
            rest = self._last_sweep + SWEEP_PERIOD_S - time.monotonic()
            if rest > 0:
                time.sleep(rest)
        for topic, (sub, msgtype) in list(self._subs.items()):
            with sub.handle:
                for _ in range(BURST):
                    got = sub.handle.take_message(sub.msg_type, True)
                    if got is None:
                        break
                    self._record(topic, msgtype, got[0], got[1])
        self._last_sweep = time.monotonic()

    def _record(self, topic: str, msgtype: str, data: bytes, info: dict) -> None:
        """Subscription callback: queue the message for the writer thread (no file work here)."""
        if topic not in self._registered:
            self._registered.add(topic)
            offered = [make_qos(**qos_numbers(i.qos_profile)) for i in self.get_publishers_info_by_topic(topic)]
            self._queue.put(("topic", topic, msgtype, offered))
        t = int(info.get("received_timestamp") or 0) or time.time_ns()
        self._queue.put(("msg", topic, t, data))
        self.received += 1

    def _write_loop(self) -> None:
        """The writer thread: add topics and write messages in arrival order; flush when idle.

        A chunk is written when full or ``flush_interval`` old (on a write), and also when no
        message came for ``flush_interval`` (so a quiet recording is on disk as well)."""
        w = self.writer
        while True:
            try:
                item = self._queue.get(timeout=self._flush_interval)
            except queue.Empty:
                w.flush()
                continue
            if item is None:
                return
            try:
                if item[0] == "msg":
                    w.write(item[1], item[2], item[3])
                else:
                    w.add_topic(item[1], item[2], item[3])
            except Exception as e:  # noqa: BLE001 - a disk error must reach finish(), not kill the thread silently
                if self._write_error is None:
                    self._write_error = e
                    self.get_logger().error(f"bag_recorder: writing {self.output} failed: {e}")

    def drain(self, executor: Executor) -> None:
        """Take every message still queued (:func:`~handgrasp_ros.nodes.node_main.drain_until_quiet`)."""
        drain_until_quiet(executor, lambda: self.received)

    def finish(self) -> None:
        """Write what is queued, finalise the bag and log the summary line."""
        self._queue.put(None)
        self._writer_thread.join()
        self.writer.close()
        counts = self.writer.counts
        per_topic = ", ".join(f"{t} {n}" for t, n in sorted(counts.items())) or "no messages"
        self.get_logger().info(f"bag_recorder: wrote {sum(counts.values())} messages to {self.output}: {per_topic}")
        if self.lost:
            self.get_logger().warning(f"bag_recorder: the middleware reported messages lost before the recorder "
                                      f"took them: {dict(sorted(self.lost.items()))}")


def main(args: list[str] | None = None) -> int:
    return run_node("bag_recorder", BagRecorder, args, events_executor=False)  # raw subscriptions


if __name__ == "__main__":
    sys.exit(main())
