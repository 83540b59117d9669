"""Helpers for integration tests: node processes from a colcon install, and a listener node."""

from __future__ import annotations

import os
import queue
import subprocess
import sys
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from handgrasp_ros.tools.process import NodeProcess as _Process

PY_VER = f"python{sys.version_info.major}.{sys.version_info.minor}"
#: Seconds to wait after an endpoint match is seen, for the remote side to match too (as
#: handgrasp_ros.tools.make_examples.wait_ready does).
MATCH_SETTLE_S = 0.5


def colcon_build(repo: Path, ws: Path) -> Path:
    """``colcon build`` of the package at ``repo`` into workspace ``ws``; returns the install prefix.

    Raises RuntimeError with colcon's output tail when the build fails.
    """
    colcon = Path(sys.executable).parent / "colcon"
    if not colcon.exists():
        raise RuntimeError(f"colcon is not installed next to {sys.executable}")
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix)
    proc = subprocess.run(
        [str(colcon), "build", "--base-paths", str(repo), "--build-base", str(ws / "build"),
         "--install-base", str(ws / "install"), "--event-handlers", "console_direct-"],
        cwd=ws, env=env, capture_output=True, text=True, timeout=300,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"colcon build failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return ws / "install"


def install_env(install: Path) -> dict[str, str]:
    """The environment ``source install/setup.bash`` would give, for the venv's ROS."""
    pkg = install / "handgrasp_ros"
    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = f"{pkg}:{sys.prefix}"
    env["PYTHONPATH"] = str(pkg / "lib" / PY_VER / "site-packages")
    env["PATH"] = f"{Path(sys.executable).parent}:{env.get('PATH', '')}"
    env["PYTHONUNBUFFERED"] = "1"
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


class NodeProcess(_Process):
    """A node executable from ``<install>/handgrasp_ros/lib/handgrasp_ros/`` in its own process."""

    @classmethod
    def start(cls, install: Path, name: str, env: dict[str, str], ros_args: Sequence[str] = (),
              params_file: Path | None = None) -> NodeProcess:
        args = [str(install / "handgrasp_ros" / "lib" / "handgrasp_ros" / name)]
        if ros_args or params_file:
            args.append("--ros-args")
            if params_file:
                args += ["--params-file", str(params_file)]
            for a in ros_args:  # node-qualified and after the file: overrides the node's own section too
                args += ["-p", f"{name}:{a}"]
        return cls(name, args, env, install.parent / f"{name}-{time.monotonic_ns()}.log")

    def wait_started(self, timeout: float = 60.0) -> NodeProcess:
        """Wait until the node has logged its first line (every node does at the end of its
        set-up, after creating its topics) or has exited. Until then a SIGINT could land in
        an import, and a topic match could be a previous test's node still leaving."""
        deadline = time.monotonic() + timeout
        while self.alive() and f"[{self.name}]" not in self.log():
            if time.monotonic() > deadline:
                raise TimeoutError(f"{self.name} did not start within {timeout} s:\n{self.log()[-2000:]}")
            time.sleep(0.05)
        return self


class Listener:
    """A test-side node that records messages per topic and publishes, spinning in a thread.

    Every subscription, publisher and client is created and destroyed on the spinning thread
    (:meth:`on_spin_thread`), between two ``spin_once`` calls: rclpy's executor raises
    ``InvalidHandle`` when an entity it is about to wait on is destroyed from another thread, and
    that ends ``spin()`` silently: every later test then received nothing (39 integration tests
    timed out with 0 messages in one CI run). If the thread still dies, the next wait says why.
    """

    SPIN_PERIOD_S = 0.01

    def __init__(self) -> None:
        if not rclpy.ok():
            rclpy.init()
        self.node = rclpy.create_node(f"test_listener_{os.getpid()}")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.messages: dict[str, list[Any]] = defaultdict(list)
        #: per topic, each message's DDS source timestamp (ns, the publisher's clock at publish):
        #: timing a publisher by these does not depend on when this process got to run
        self.source_stamps_ns: dict[str, list[int]] = defaultdict(list)
        self.lock = threading.Lock()
        self._subs: dict[str, Any] = {}
        self._pubs: dict[str, Any] = {}
        self._calls: queue.SimpleQueue[tuple[Callable[[], Any], Future]] = queue.SimpleQueue()
        self._running = True
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            while self._running:
                while not self._calls.empty():
                    fn, fut = self._calls.get()
                    try:
                        fut.set_result(fn())
                    except BaseException as e:  # handed to the caller, not the spin loop
                        fut.set_exception(e)
                self.executor.spin_once(timeout_sec=self.SPIN_PERIOD_S)
        except BaseException as e:
            self.error = e
            raise

    def check_alive(self) -> None:
        """Raise at once when the spinning thread has died (no message can arrive any more)."""
        if not self._thread.is_alive():
            raise RuntimeError(f"the listener's spinning thread died: {self.error!r}")

    def on_spin_thread(self, fn: Callable[[], Any], timeout: float = 10.0) -> Any:
        """Run ``fn()`` on the spinning thread between two spins and return its result."""
        self.check_alive()
        fut: Future = Future()
        self._calls.put((fn, fut))
        return fut.result(timeout=timeout)

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None], qos):
        return self.on_spin_thread(lambda: self.node.create_subscription(msg_type, topic, callback, qos))

    def create_publisher(self, msg_type: type, topic: str, qos):
        return self.on_spin_thread(lambda: self.node.create_publisher(msg_type, topic, qos))

    def create_client(self, srv_type: type, name: str):
        return self.on_spin_thread(lambda: self.node.create_client(srv_type, name))

    def destroy(self, entity: Any) -> None:
        """Destroy a subscription, publisher or client of this node (on the spinning thread)."""
        kind = type(entity).__name__.lower()
        self.on_spin_thread(lambda: getattr(self.node, f"destroy_{kind}")(entity))

    def subscribe(self, topic: str, msg_type: type, latched: bool = False, depth: int = 1000) -> None:
        if topic in self._subs:
            return
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)

        def cb(msg, info, topic=topic):
            with self.lock:
                self.messages[topic].append(msg)
                self.source_stamps_ns[topic].append(info["source_timestamp"])

        self._subs[topic] = self.create_subscription(msg_type, topic, cb, qos)

    def unsubscribe(self, topic: str) -> None:
        sub = self._subs.pop(topic, None)
        if sub is not None:
            self.destroy(sub)
        self.clear(topic)

    def publisher(self, topic: str, msg_type: type, depth: int = 1000):
        if topic not in self._pubs:
            self._pubs[topic] = self.create_publisher(msg_type, topic, depth)
        return self._pubs[topic]

    def drop_publishers(self) -> None:
        for pub in self._pubs.values():
            self.destroy(pub)
        self._pubs.clear()

    def wait_for_subscribers(self, *topics: str, timeout: float = 30.0, settle: float | None = None) -> None:
        """Wait until each of our publishers on ``topics`` is matched with a subscriber, then
        ``settle`` s (default :data:`MATCH_SETTLE_S`) once for all of them.

        A match seen by our writer does not mean the remote reader has matched our writer yet
        (DDS discovers the two directions independently); a reliable volatile reader drops data
        from a writer it has not matched, so a message published in between is lost. The settle
        covers that window: under load it was up to a few hundred ms here.
        """
        deadline = time.monotonic() + timeout
        for topic in topics:
            pub = self._pubs[topic]
            while pub.get_subscription_count() == 0:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no subscriber appeared on {topic} within {timeout} s")
                time.sleep(0.02)
        time.sleep(MATCH_SETTLE_S if settle is None else settle)

    def wait_for_publishers(self, *topics: str, timeout: float = 30.0, settle: float | None = None) -> None:
        """Wait until each subscribed ``topic`` is matched with a publisher (so its first message
        is not lost), then ``settle`` s once (the other direction, see :meth:`wait_for_subscribers`)."""
        deadline = time.monotonic() + timeout
        for topic in topics:
            sub = self._subs[topic]
            while sub.get_publisher_count() == 0:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no publisher matched on {topic} within {timeout} s")
                time.sleep(0.02)
        time.sleep(MATCH_SETTLE_S if settle is None else settle)

    def get(self, topic: str) -> list[Any]:
        with self.lock:
            return list(self.messages[topic])

    def clear(self, topic: str | None = None) -> None:
        with self.lock:
            if topic is None:
                self.messages.clear()
                self.source_stamps_ns.clear()
            else:
                self.messages[topic] = []
                self.source_stamps_ns[topic] = []

    def publish_times(self, topic: str) -> np.ndarray:
        """Source timestamps (s) of the messages received on ``topic``, in arrival order."""
        with self.lock:
            return np.array(self.source_stamps_ns[topic], dtype=float) * 1e-9

    def wait_for(self, topic: str, predicate: Callable[[list[Any]], bool] = bool, timeout: float = 30.0,
                 procs: Sequence[NodeProcess] = ()) -> list[Any]:
        """Wait until ``predicate(messages on topic)`` holds; fail early if a node process died."""
        deadline = time.monotonic() + timeout
        while True:
            msgs = self.get(topic)
            if predicate(msgs):
                return msgs
            self.check_alive()
            for p in procs:
                if not p.alive():
                    raise AssertionError(f"{p.name} exited with {p.proc.returncode}:\n{p.log()[-3000:]}")
            if time.monotonic() > deadline:
                raise TimeoutError(f"condition on {topic} not met within {timeout} s ({len(msgs)} messages)")
            time.sleep(0.02)

    def close(self) -> None:
        self._running = False
        self._thread.join(timeout=5.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown()
