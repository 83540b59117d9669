"""The one ``main()`` of every node: init, spin until SIGINT/SIGTERM, finish, shut down.

rclpy's own signal handler shuts the context down while the executor may be taking a
message, which can end a node with a traceback and exit code 1; instead the signals set a
flag (:mod:`~handgrasp_ros.nodes.stop_signal`) and the node stops between callbacks. The
executor is rclpy's C++ events executor where available (:func:`make_executor`). A
node may define ``drain(executor)`` (take what is still queued, e.g. with
:func:`drain_until_quiet`) and ``finish()`` (write files, log a summary); what it published
last is then given up to :data:`ACK_WAIT_S` to reach its reliable readers before the node is
destroyed (a destroyed writer drops what no reader has acknowledged yet). A
:class:`HandgraspError` while building it is one line on stderr and exit code 2.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from handgrasp_ros.exceptions import ConfigError, HandgraspError
from handgrasp_ros.nodes.stop_signal import stop_on_signals

RCLError = _rclpy.RCLError

#: The interpreter's thread switch interval in every node, s (Python's default: 0.005). The
#: executor thread takes each message in Python, so it needs the GIL once per callback; while a
#: worker thread computes (contact_node's and grasp_node's stages, rerun_node's writer) a thread
#: asking for the GIL waits up to one interval. At 5 ms the executor was served ~100-200 callbacks/s
#: under a busy worker, fewer than grasp_node's 600/s at 300 Hz (a cloud and a joint state per
#: input): the subscription queues overflowed uncounted, and the clouds queued late then skipped
#: as stale. 0.5 ms serves ~4x as many; a switch costs microseconds.
SWITCH_INTERVAL_S = 0.0005
#: A stopping stage takes what is still queued for it until nothing has arrived for this long, s
#: (:func:`drain_until_quiet`) ...
DRAIN_QUIET_S = 0.3
#: ... and for at most this long, s.
DRAIN_LIMIT_S = 10.0
#: s a stopping node waits, over all its publishers, for its reliable readers to acknowledge
#: what it published last (the answers to a drained backlog).
ACK_WAIT_S = 1.0


def drain_until_quiet(executor: Executor, received: Callable[[], int], quiet_s: float = DRAIN_QUIET_S,
                      limit_s: float = DRAIN_LIMIT_S) -> None:
    """Spin ``executor`` until ``received()`` (the node's count of inputs taken) has not changed
    for ``quiet_s``, or ``limit_s`` has passed: the inputs still in the middleware's queues when
    a stop was asked for are taken (and so answered or counted) instead of lost with the node."""
    deadline = time.monotonic() + limit_s
    last, last_change = received(), time.monotonic()
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
        if received() != last:
            last, last_change = received(), time.monotonic()
        elif time.monotonic() - last_change >= quiet_s:
            break


def wait_for_acks(node: Node, timeout_s: float = ACK_WAIT_S) -> None:
    """Give the node's reliable readers up to ``timeout_s`` (in all) to acknowledge what it published."""
    deadline = time.monotonic() + timeout_s
    for pub in list(node.publishers):
        left = deadline - time.monotonic()
        if left <= 0 or not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
            return


def make_executor(events: bool = True) -> Executor:
    """rclpy's C++ events executor (Jazzy, ``rclpy.experimental``) when ``events``, else the Python one.

    Measured across the pipeline (``bench/bench_pipeline_latency.py``): wrist angle -> verdict
    at 100 Hz 5.2 -> 3.3 ms median, 33 -> 7 ms p99; ``HANDGRASP_EXECUTOR=single`` selects
    rclpy's SingleThreadedExecutor for every node. Nodes with raw subscriptions keep the Python
    executor: the events executor fails taking serialized messages (rclpy 7.1.6: "SystemError:
    null argument to internal routine").
    """
    if events and os.environ.get("HANDGRASP_EXECUTOR", "events") != "single":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # an rclpy older than Jazzy's
            pass
        else:
            return EventsExecutor()
    return SingleThreadedExecutor()


def init_ros(args: list[str] | None = None) -> None:
    """``rclpy.init`` without rclpy's signal handlers; a command line or params file rcl cannot
    parse (e.g. a YAML list mixing types, a key without a value) raises :class:`ConfigError`
    with rcl's message instead of an RCLError traceback."""
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as e:
        rclpy.try_shutdown()
        why = str(e).splitlines()[0].split(", at /")[0].removeprefix("failed to initialize rcl: ")
        raise ConfigError(f"cannot read the ROS arguments / params file: {why}") from None


def run_node(name: str, factory: Callable[[], Node], args: list[str] | None = None, *,
             events_executor: bool = True) -> int:
    """Build the node with ``factory`` and spin it until a stop signal; returns the exit code.

    ``events_executor``: spin with rclpy's events executor (see :func:`make_executor`)."""
    try:
        init_ros(args)
    except HandgraspError as e:
        print(f"{name}: error: {e}", file=sys.stderr)
        return 2
    stop = stop_on_signals()
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    try:
        node = factory()
    except (HandgraspError, ParameterException) as e:
        print(f"{name}: error: {e}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = make_executor(events_executor)
    executor.add_node(node)
    try:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
        if hasattr(node, "drain"):
            node.drain(executor)
    finally:
        if hasattr(node, "finish"):
            node.finish()
        wait_for_acks(node)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
