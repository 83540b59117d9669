"""rerun_node: logs the suite's topics live to Rerun (a saved .rrd or a local web viewer).

Subscribes (any subset may be running): ``/hand/joint_states``, ``/hand/fold``,
``/hand/fingertips``, ``/grasp/joint_states``, ``/grasp/contacts`` (PointCloud2, decoded with
:mod:`handgrasp_ros.ros.contact_cloud`),
``/grasp/wrench/<finger>``, ``/grasp/wrench/net``, ``/grasp/cable_tension``,
``/grasp/verdict``, ``/robot_description`` (latched; only noted: the hand config gives the
geometry); the object is its owner's (``object_source``, default ``/contact_node``, confirmed
with it: :mod:`~handgrasp_ros.nodes.object_input`), and each object recorded is logged with its
``object_revision`` and ``object_id``. Entity paths: see
:mod:`handgrasp_ros.viz.rerun_log`; ``plots/normal_force/<finger>`` are the verdict's
``normal_force_<finger>_N`` (:func:`handgrasp_ros.grasp.finger_wrenches.finger_normal_forces`).

The hand is drawn from ``/hand/joint_states`` until the first ``/grasp/joint_states`` arrives
(the configuration with fingers stopped at the object), then from that topic only. The
``time`` timeline follows message stamps; unstamped messages (Float64) get the node clock.

Parameters: ``save`` (path of an .rrd to write; empty: no file), ``rrd_footer`` (false: the
file has no chunk manifest at its end, so the node's memory stays flat however long it records;
true: Rerun's file sink keeps that manifest in memory until the node stops, ~0.3 KB per chunk,
a few hundred chunks per second: for short recordings that want fast random access; ``rerun rrd
optimize`` adds a footer to a finished file too), ``connect`` (URL of a
running Rerun viewer/proxy), otherwise a local ``rerun --serve-web`` bound to 127.0.0.1 on
``grpc_port``/``web_port`` (0: free ports); ``hand_config``; ``mu`` and ``cone_facets``
(friction cones drawn at contacts, as the grasp node's); the shared object parameters of
:mod:`handgrasp_ros.nodes.object_params`, read-only while following an owner (with
``object_source:=''`` the node owns its object and takes ``/grasp/object`` and
``/grasp/object_pose`` itself; ``shape`` empty: no object until a mesh arrives).
``log_rate_hz`` (default 30): each stream is logged at most this often (by arrival time); the
messages in between are skipped and counted (``thinned`` in the summary at exit).

Off the callback path (issue 18): a subscription callback only thins and queues the message
(a bounded queue, :data:`QUEUE_LIMIT`; overflow drops the oldest, counted); one writer thread
takes the queue every :data:`WRITE_PERIOD_S` (0.1 s; :data:`SAVE_WRITE_PERIOD_S`, 1 s, when only
saving a file: fewer chunks, see there), decodes, checks and logs it to Rerun in one batch
(hand frames as columns). So the recording never holds up the executor, and its CPU use is
bounded by ``log_rate_hz`` rather than by the input rate. The object's mesh is logged again
only when its geometry changes (a pose change logs the transform only).
SIGINT/SIGTERM: the queued messages are taken, then the recording is flushed and closed.
"""

from __future__ import annotations

import math
import re
import sys
import threading
import time
from collections import Counter, deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64, String

from handgrasp_ros import topics
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.node_main import run_node
from handgrasp_ros.nodes.object_input import ObjectInput
from handgrasp_ros.nodes.parameters import CONE_FACETS, HAND_CONFIG, MU, Param, ParameterSet
from handgrasp_ros.nodes.qos import LATCHED, input_qos
from handgrasp_ros.ros.contact_cloud import cloud_to_contacts
from handgrasp_ros.ros.joint_state_msg import JointLimits, JointStateReader, JointStateRejected
from handgrasp_ros.viz.rerun_log import GraspRecorder, Nanos, time_ns

_LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
#: The verdict's per-finger normal force key (``plots/normal_force/<finger>``).
_NORMAL_FORCE_KEY = re.compile(r"normal_force_([a-z]+)_N")
#: Messages waiting for the writer thread at most (the oldest are dropped beyond, counted).
QUEUE_LIMIT = 2000
#: The writer thread logs what is queued every this many seconds, s (a viewer watching live).
WRITE_PERIOD_S = 0.1
#: ... and when only saving a file (nobody watches): every hand frame buffered this long goes out
#: as one chunk per entity, and Rerun's batcher flushes as often. Rerun's file sink keeps ~26 B
#: per chunk even without a footer (``python -m bench.bench_rerun_memory``): 0.1 s made ~290
#: chunks/s (~0.45 MB/min), 1 s makes ~37 chunks/s.
SAVE_WRITE_PERIOD_S = 1.0


def _stamp_or_now(node: RerunNode, header) -> Nanos:
    """The message stamp, or (unstamped) the time the message arrived."""
    ns = time_ns(header.stamp)
    return Nanos(ns if ns > 0 else node._arrival_ns or node.get_clock().now().nanoseconds)


_SINK = "the recording (file, viewer connection or served viewer) is opened at start-up: restart the node"

#: rerun_node's parameters (code defaults = config/handgrasp.yaml); the object parameters follow
#: ``object_source`` (:class:`ObjectInput`).
PARAMETERS = (
    Param("save", "", "path of an .rrd recording to write; empty: no file", read_only=_SINK),
    Param("rrd_footer", False, "end the .rrd with Rerun's chunk manifest (held in memory until the node stops: "
          "grows with the recording; false keeps memory flat)", read_only=_SINK),
    Param("connect", "", "URL of a running Rerun viewer / proxy; empty: serve one", read_only=_SINK),
    Param("grpc_port", 9876, "port of the served viewer's gRPC proxy (0: a free port)", low=0, high=65535,
          read_only=_SINK),
    Param("web_port", 9090, "port of the served web viewer (0: a free port)", low=0, high=65535, read_only=_SINK),
    HAND_CONFIG,
    MU,
    CONE_FACETS,
    Param("log_rate_hz", 30.0, "messages logged per second and stream at most (the newest of a burst is kept)",
          low=0.0, high=10_000.0, low_open=True),
)


class RerunNode(Node):
    def __init__(self) -> None:
        super().__init__("rerun_node")
        self.params = ParameterSet(self, PARAMETERS)
        self.bad = BadInputLog(self.get_logger())
        config = load_hand_config(self.params["hand_config"] or None)
        self.kin = HandKinematics(config)
        self.joint_states = JointStateReader(self.kin, JointLimits(config))
        self.mu = float(self.params["mu"])
        self.cone_facets = int(self.params["cone_facets"])
        self.params.on_change(("mu", "cone_facets"), self._prepare_cones)
        rate = float(self.params["log_rate_hz"])
        self.log_period_ns = int(1e9 / rate)
        self.params.on_change(("log_rate_hz",), self._prepare_rate)
        self._queue: deque[tuple[str, object]] = deque()
        self._lock = threading.Lock()
        self._last_taken: dict[str, int] = {}
        self._pending: dict[str, tuple[int, object]] = {}
        self.thinned: Counter[str] = Counter()
        self.overflow = 0
        self.object_input = ObjectInput(self, self.params, on_change=self._on_object, owner=False)
        obj = self.object_input.obj

        self._write_period = WRITE_PERIOD_S
        save = str(self.params["save"] or "")
        connect = str(self.params["connect"] or "")
        if save:
            footer = bool(self.params["rrd_footer"])
            self.recorder = GraspRecorder(kinematics=self.kin, save=save, footer=footer,
                                          flush_tick_s=SAVE_WRITE_PERIOD_S, batch_frames=1_000_000)
            self._write_period = SAVE_WRITE_PERIOD_S
            where = f"writing {save} ({'with' if footer else 'without'} a chunk manifest footer)"
        elif connect:
            self.recorder = GraspRecorder(kinematics=self.kin, connect=connect)
            where = f"streaming to {connect}"
        else:
            try:
                self.recorder = GraspRecorder(kinematics=self.kin, serve=True,
                                              grpc_port=int(self.params["grpc_port"]),
                                              web_port=int(self.params["web_port"]))
            except RuntimeError as e:
                raise HandgraspError(f"cannot serve a Rerun viewer: {e} (give save:=<file.rrd> instead)") from None
            where = f"web viewer at {self.recorder.web_url}"
        if obj is not None:
            self.recorder.log_object(Nanos(self.get_clock().now().nanoseconds), obj)

        self._grasp_js_seen = False
        self._last_stamp_ns = 0
        self._callbacks = 0
        self._contacts: tuple[np.ndarray, np.ndarray, list[str], list[str]] | None = None
        self._finger_forces: dict[str, tuple[int, np.ndarray]] = {}
        self._arrival_ns = 0
        self._stop = threading.Event()
        self._writer = threading.Thread(target=self._write_loop, name="rerun_writer", daemon=True)
        self._writer.start()

        def sub(typ, topic, kind, qos=None):
            self.create_subscription(typ, topic, lambda m, k=kind: self._take(k, m),
                                     qos or input_qos("rerun_node", topic))

        sub(JointState, topics.JOINT_STATES, "hand joint state")
        self.object_input.subscribe(self.bad)
        sub(JointState, topics.GRASP_JOINT_STATES, "grasp joint state")
        sub(Float64, topics.FOLD, "fold")
        sub(PoseArray, topics.FINGERTIPS, "fingertips")
        sub(PoseArray, topics.GRASP_FINGERTIPS, "grasp fingertips")
        sub(PointCloud2, topics.CONTACTS, "contacts")
        for f in (*config.finger_names, "palm"):  # grasp_node publishes the palm's when it touches
            sub(WrenchStamped, topics.finger_wrench(f), f"wrench {f}")
        sub(WrenchStamped, topics.WRENCH_NET, "net wrench")
        sub(Float64, topics.CABLE_TENSION, "cable tension")
        sub(DiagnosticArray, topics.VERDICT, "verdict")
        sub(String, topics.ROBOT_DESCRIPTION, "robot description", LATCHED)
        self.get_logger().info(f"rerun_node: {where}, at most {rate:g} messages/s per stream"
                               + (f", object {obj.name}" if obj is not None else ""))

    def _prepare_cones(self, values, changed):
        """mu / cone_facets at run time: the next contacts are drawn with them."""
        def commit() -> None:
            self.mu, self.cone_facets = float(values["mu"]), int(values["cone_facets"])

        return commit

    def _prepare_rate(self, values, changed):
        """log_rate_hz at run time: the thinning period of every stream from the next message on."""
        def commit() -> None:
            self.log_period_ns = int(1e9 / float(values["log_rate_hz"]))

        return commit

    # ------------------------------------------------------------------ callback path
    def _take(self, kind: str, msg) -> None:
        """Subscription callback: thin to ``log_rate_hz`` per stream, queue for the writer thread.

        A message within ``1 / log_rate_hz`` of the last one taken of its stream replaces that
        stream's pending message; the writer takes the pending one once the period has passed, so
        the newest message of a burst is logged. Every message replaced, or pending when a newer
        one is taken, is counted as thinned: logged + thinned = received, per stream."""
        now = time.monotonic_ns()
        self._callbacks += 1
        if kind in ("hand joint state", "grasp joint state"):
            self._last_stamp_ns = max(self._last_stamp_ns, time_ns(msg.header.stamp))
        item = (self.get_clock().now().nanoseconds, msg)
        with self._lock:
            last = self._last_taken.get(kind)
            if last is not None and now - last < self.log_period_ns and kind != "robot description":
                if kind in self._pending:
                    self.thinned[kind] += 1
                self._pending[kind] = item
                return
            self._last_taken[kind] = now
            if self._pending.pop(kind, None) is not None:  # a newer one is taken: the pending one is skipped
                self.thinned[kind] += 1
        self._put(kind, item)

    def _put(self, kind: str, item) -> None:
        with self._lock:
            if len(self._queue) >= QUEUE_LIMIT:
                self._queue.popleft()
                self.overflow += 1
            self._queue.append((kind, item))

    def _on_object(self, obj) -> None:
        """A new object (the owner's, read back from it: parameters, /grasp/object or /grasp/object_pose)."""
        s = self.object_input.state()
        self.get_logger().info(f"recording object revision {s.revision}, id {s.object_id or 'none'}: "
                               f"{obj.name if obj is not None else 'none'}")
        if obj is not None:
            self._put("object", (self.get_clock().now().nanoseconds, obj))

    # ------------------------------------------------------------------ writer thread
    def _write_loop(self) -> None:
        while not self._stop.wait(self._write_period):
            self._write_queued()

    def _write_queued(self, everything: bool = False) -> None:
        now = time.monotonic_ns()
        with self._lock:
            for kind in [k for k in self._pending if everything or now - self._last_taken[k] >= self.log_period_ns]:
                self._queue.append((kind, self._pending.pop(kind)))
                self._last_taken[kind] = now
            items, self._queue = list(self._queue), deque()
        handlers = {"hand joint state": self.on_hand_joint_states, "grasp joint state": self.on_grasp_joint_states,
                    "fold": self.on_fold, "fingertips": self.on_fingertips,
                    "grasp fingertips": lambda m: self.on_fingertips(m, "kinematics/grasp_fingertips"),
                    "contacts": self.on_contacts,
                    "net wrench": self.on_net_wrench, "cable tension": self.on_tension, "verdict": self.on_verdict,
                    "robot description": self.on_robot_description, "object": self._log_object}
        for kind, (arrival_ns, item) in items:
            self._arrival_ns = arrival_ns
            try:
                if kind.startswith("wrench "):
                    self.on_finger_wrench(kind[len("wrench "):], item)
                else:
                    handlers[kind](item)
            except (HandgraspError, ValueError, TypeError, KeyError) as e:
                self.bad.drop(kind, f"cannot log: {e}")
        if items:
            self.recorder.flush_hand()

    def _log_object(self, obj) -> None:
        self.recorder.log_object(Nanos(self._arrival_ns), obj)

    # ------------------------------------------------------------------ hand
    def _angles(self, msg: JointState, kind: str):
        try:
            return self.joint_states.angles(msg)
        except JointStateRejected as e:
            self.bad.drop(f"{kind} ({e.kind})", str(e))
            return None

    def on_hand_joint_states(self, msg: JointState) -> None:
        if self._grasp_js_seen:
            return
        a = self._angles(msg, "hand joint state")
        if a is not None:
            self._log_hand(msg, a)

    def on_grasp_joint_states(self, msg: JointState) -> None:
        a = self._angles(msg, "grasp joint state")
        if a is None:
            return
        if not self._grasp_js_seen:
            self._grasp_js_seen = True
            self.get_logger().info("drawing the hand from /grasp/joint_states from now on")
        self._log_hand(msg, a)

    def _log_hand(self, msg: JointState, angles: np.ndarray) -> None:
        self.recorder.log_hand(_stamp_or_now(self, msg.header), angles)

    def on_fold(self, msg: Float64) -> None:
        if not math.isfinite(msg.data):
            self.bad.drop("fold", f"not finite: {msg.data}")
            return
        self.recorder.log_scalars(Nanos(self._arrival_ns), fold=msg.data)

    def on_fingertips(self, msg: PoseArray, entity: str = "kinematics/fingertips") -> None:
        """/hand/fingertips (free hand) -> ``kinematics/fingertips``; /grasp/fingertips (stopped
        hand) -> ``kinematics/grasp_fingertips``."""
        p = np.array([[q.position.x, q.position.y, q.position.z] for q in msg.poses], dtype=float).reshape(-1, 3)
        if not np.all(np.isfinite(p)):
            self.bad.drop("fingertips", "non-finite position")
            return
        self.recorder.log_fingertips(_stamp_or_now(self, msg.header), p, entity)

    # ------------------------------------------------------------------ grasp
    def _decode_cloud(self, msg: PointCloud2):
        """(points, normals, fingers, links) of a /grasp/contacts cloud."""
        cs = cloud_to_contacts(msg, self.kin.link_names)
        P = np.array([c.point for c in cs], dtype=float).reshape(-1, 3)
        N = np.array([c.normal for c in cs], dtype=float).reshape(-1, 3)
        return P, N, [c.finger for c in cs], [c.link for c in cs]

    def on_contacts(self, msg: PointCloud2) -> None:
        try:
            dec = self._decode_cloud(msg)
        except (HandgraspError, ValueError, KeyError, TypeError) as e:
            self.bad.drop("contacts", str(e))
            return
        P, N, fingers, links = dec
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(N))):
            self.bad.drop("contacts", "non-finite point or normal")
            return
        self._contacts = dec
        self.recorder.log_contacts(_stamp_or_now(self, msg.header), P, N, labels=links or None,
                                   mu=self.mu, cone_facets=self.cone_facets)

    def _finger_anchor(self, finger: str) -> np.ndarray | None:
        if self._contacts is None:
            return None
        P, _, fingers, _ = self._contacts
        idx = [i for i, f in enumerate(fingers) if f == finger]
        return P[idx].mean(axis=0) if idx else None

    def on_finger_wrench(self, finger: str, msg: WrenchStamped) -> None:
        f = np.array([msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z], dtype=float)
        if not np.all(np.isfinite(f)):
            self.bad.drop("finger wrench", f"non-finite force from {finger}")
            return
        t = _stamp_or_now(self, msg.header)
        self._finger_forces[finger] = (int(t), f)
        # Draw the latest force of every finger that has contacts, tip at its contacts' mean point.
        names, origins, forces = [], [], []
        for name, (_, force) in self._finger_forces.items():
            anchor = self._finger_anchor(name)
            if anchor is not None:
                names.append(name)
                origins.append(anchor)
                forces.append(force)
        if names:
            self.recorder.log_forces(t, np.array(origins), np.array(forces), labels=names)

    def on_net_wrench(self, msg: WrenchStamped) -> None:
        f = np.array([msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z], dtype=float)
        if not np.all(np.isfinite(f)):
            self.bad.drop("net wrench", "non-finite force")
            return
        self.recorder.log_net_force(_stamp_or_now(self, msg.header), f)

    def on_tension(self, msg: Float64) -> None:
        if math.isnan(msg.data):
            return  # NaN = the grasp cannot hold (documented), not a bad message: nothing to plot
        if not math.isfinite(msg.data):
            self.bad.drop("cable tension", f"not finite: {msg.data}")
            return
        self.recorder.log_scalars(Nanos(self._arrival_ns), cable_tension=msg.data)

    def on_verdict(self, msg: DiagnosticArray) -> None:
        if not msg.status:
            self.bad.drop("verdict", "DiagnosticArray without status")
            return
        st = msg.status[0]
        level = st.level[0] if isinstance(st.level, (bytes, bytearray)) else int(st.level)
        values = {kv.key: kv.value for kv in st.values}
        # The per-finger normal forces as grasp_node computed them (grasp.finger_wrenches, the one
        # definition): plotted from the verdict, not recomputed here from wrenches and normals.
        normal = {}
        for key, text in values.items():
            m = _NORMAL_FORCE_KEY.fullmatch(key)
            if m is not None:
                try:
                    normal[m.group(1)] = float(text)
                except ValueError:
                    self.bad.drop("verdict", f"{key} = {text!r} is not a number")
                    return
        t = _stamp_or_now(self, msg.header)
        self.recorder.log_verdict(t, _LEVELS.get(level, str(level)), st.message, values)
        if normal:
            self.recorder.log_scalars(t, normal_forces=normal)

    def on_robot_description(self, msg: String) -> None:
        self.get_logger().info(f"/robot_description received ({len(msg.data)} chars); geometry comes from the hand config")

    # ------------------------------------------------------------------ shutdown
    def drain(self, executor, quiet_s: float = 0.25, budget_s: float = 3.0) -> None:
        """Take the messages still queued: until a joint state stamped after the stop request
        arrives (the backlog is caught up), nothing arrives for ``quiet_s``, or ``budget_s``."""
        stop_ns = self.get_clock().now().nanoseconds
        lag = (stop_ns - self._last_stamp_ns) * 1e-9 if self._last_stamp_ns else float("nan")
        start = last = time.monotonic()
        n0 = self._callbacks
        while True:
            executor.spin_once(timeout_sec=0.02)
            now = time.monotonic()
            if self._callbacks != n0:
                n0, last = self._callbacks, now
            if self._last_stamp_ns >= stop_ns or now - last > quiet_s or now - start > budget_s:
                break
        self.get_logger().info(f"stopping: joint states were {lag:.3f} s behind; drained for {time.monotonic() - start:.3f} s")

    def finish(self) -> None:
        self._stop.set()
        self._writer.join(timeout=10.0)
        self._write_queued(everything=True)
        self.recorder.close()
        self.get_logger().info(f"recorded {self.recorder.frames} hand frames"
                               + (f" to {self.recorder.save_path}" if self.recorder.save_path else "")
                               + f"; object meshes logged {self.recorder.objects_logged}"
                               + f"; thinned to log_rate_hz {dict(self.thinned)}; queue overflow {self.overflow}")
        if self.bad.total:
            self.get_logger().info(f"dropped messages: {dict(self.bad.counts)}")


def main(args: list[str] | None = None) -> int:
    return run_node("rerun_node", RerunNode, args)


if __name__ == "__main__":
    sys.exit(main())
