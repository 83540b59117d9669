"""Shared harness of the ROS pipeline benchmarks (latency, throughput).

Starts cable_node -> contact_node -> grasp_node, with kinematics_node alongside, each its own
process from a colcon build, with the package's ``config/handgrasp.yaml`` (the default object: a
cup-sized cylinder; gravity ``[0, -1, 0]``). A driver node in this process publishes
``/hand/wrist_angle`` at a paced rate with a distinct value per input, and records the receive
time (``time.perf_counter_ns``, in its subscription callback) of ``/hand/joint_states``,
``/grasp/joint_states``, ``/grasp/verdict``, ``/hand/fingertips`` and ``/grasp/fingertips``.

Matching: cable_node stamps each joint state (ROS time at publish) and every later stage copies
that stamp. The driver knows the fold each input commands (the same :class:`CableModel`), so a
joint state's ``index_mcp`` angle names its input exactly; ``t0`` is taken just before
``publish`` of that input; latency of a stage = receive time of its output for that stamp - t0.
Joint states the node's own timer sends (``rate_hz``, only in ticks without input) match no input
and are ignored for latency (they still load the pipeline, as in use).
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.integration.ros_harness import NodeProcess, colcon_build, install_env  # noqa: E402

NODES = ("cable_node", "contact_node", "grasp_node", "kinematics_node")
CLK_TCK = os.sysconf("SC_CLK_TCK")
PAGE = os.sysconf("SC_PAGE_SIZE")


def build(ws: Path) -> Path:
    """colcon build into ``ws`` (reused when ``ws/install`` already holds the package)."""
    if (ws / "install" / "handgrasp_ros" / "lib" / "handgrasp_ros" / "grasp_node").exists():
        return ws / "install"
    ws.mkdir(parents=True, exist_ok=True)
    return colcon_build(REPO, ws)


# ---------------------------------------------------------------------------------- /proc
def _session_pids(sid: int) -> list[int]:
    """Every live process of session ``sid`` (a node started with start_new_session, and any re-exec child)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as fh:
                rest = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(rest[3]) == sid:  # field 6 (session), after state, ppid, pgrp
            out.append(int(d))
    return out


def proc_sample(sid: int) -> dict:
    """CPU seconds (utime + stime), RSS / peak RSS and RSS's anonymous / file-backed parts (bytes)
    summed over the session's processes. The file-backed part (shared libraries) depends on the
    page cache: right after an install the freshly written library files are mapped in larger
    pieces (measured: contact_node 203 MB peak just after ``pip install``, 177 MB 40 min later,
    the same anonymous memory)."""
    cpu, rss, hwm, anon, file_ = 0.0, 0, 0, 0, 0
    for pid in _session_pids(sid):
        try:
            with open(f"/proc/{pid}/stat") as fh:
                rest = fh.read().rsplit(")", 1)[1].split()
            cpu += (int(rest[11]) + int(rest[12])) / CLK_TCK  # fields 14, 15
            with open(f"/proc/{pid}/status") as fh:
                for line in fh:
                    if line.startswith("VmRSS:"):
                        rss += int(line.split()[1]) * 1024
                    elif line.startswith("VmHWM:"):
                        hwm += int(line.split()[1]) * 1024
                    elif line.startswith("RssAnon:"):
                        anon += int(line.split()[1]) * 1024
                    elif line.startswith("RssFile:"):
                        file_ += int(line.split()[1]) * 1024
        except OSError:
            continue
    return {"cpu_s": cpu, "rss": rss, "hwm": hwm, "anon": anon, "file": file_, "t": time.monotonic()}


def self_sample() -> dict:
    t = os.times()
    with open("/proc/self/status") as fh:
        rss = next(int(line.split()[1]) * 1024 for line in fh if line.startswith("VmRSS:"))
    return {"cpu_s": t.user + t.system, "rss": rss, "hwm": rss, "anon": 0, "file": 0, "t": time.monotonic()}


def usage(a: dict, b: dict) -> dict:
    wall = max(b["t"] - a["t"], 1e-9)
    return {"cpu_percent": 100.0 * (b["cpu_s"] - a["cpu_s"]) / wall, "rss_MB": b["rss"] / 1e6,
            "peak_rss_MB": max(a["hwm"], b["hwm"]) / 1e6, "anon_MB": b["anon"] / 1e6, "file_MB": b["file"] / 1e6}


# ---------------------------------------------------------------------------------- pipeline
@dataclass
class RunResult:
    rate_hz: float
    n: int
    t_pub: np.ndarray                      # (n,) ns
    stamp_of: list                         # input i -> joint-state stamp key or None
    recv: dict[str, dict] = field(default_factory=dict)  # topic -> {stamp: [recv ns, ...]}
    usage: dict[str, dict] = field(default_factory=dict)
    send_late_ms_p99: float = 0.0

    def latency_ms(self, topic: str) -> np.ndarray:
        """Per input with an output on ``topic``: first receive - publish, ms (NaN when none)."""
        out = np.full(self.n, np.nan)
        got = self.recv.get(topic, {})
        for i, key in enumerate(self.stamp_of):
            if key is not None and key in got:
                out[i] = (got[key][0] - self.t_pub[i]) * 1e-6
        return out


class Pipeline:
    """The four nodes as processes plus a driver node in this process."""

    TOPICS = ("/hand/joint_states", "/grasp/joint_states", "/grasp/verdict", "/hand/fingertips", "/grasp/fingertips")

    def __init__(self, install: Path, nodes: Sequence[str] = NODES) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64

        from handgrasp_ros.hand.cable import CableModel
        from handgrasp_ros.hand.config import load_hand_config

        self.config = load_hand_config()
        self.cable = CableModel(self.config)
        self.i_mcp = list(self.config.joint_names).index("index_mcp")
        env = install_env(install)
        share = install / "handgrasp_ros" / "share" / "handgrasp_ros" / "config"
        self.procs = {n: NodeProcess.start(install, n, env, params_file=share / "handgrasp.yaml") for n in nodes}
        if not rclpy.ok():
            rclpy.init()
        self.node = rclpy.create_node(f"bench_pipeline_{os.getpid()}")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.recv: dict[str, dict] = {t: {} for t in self.TOPICS}
        self.hand_mcp: dict = {}  # joint-state stamp -> index_mcp angle
        qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
        types = {"/hand/joint_states": JointState, "/grasp/joint_states": JointState,
                 "/grasp/verdict": DiagnosticArray, "/hand/fingertips": PoseArray, "/grasp/fingertips": PoseArray}
        for topic, typ in types.items():
            self.node.create_subscription(typ, topic, self._cb(topic), qos)
        self.pub = self.node.create_publisher(Float64, "/hand/wrist_angle", QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        self.Float64 = Float64
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def _cb(self, topic: str):
        rec = self.recv[topic]
        hand = topic == "/hand/joint_states"
        clock = time.perf_counter_ns

        def cb(msg):
            t = clock()
            key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            with self.lock:
                rec.setdefault(key, []).append(t)
                if hand:
                    self.hand_mcp[key] = msg.position[self.i_mcp]
        return cb

    def wait_ready(self, timeout: float = 60.0) -> None:
        """Until every node runs and a verdict comes back for an input (first closure computed)."""
        deadline = time.monotonic() + timeout
        while self.pub.get_subscription_count() == 0 or any(self.node.count_publishers(t) == 0 for t in self.TOPICS):
            self._check_alive()
            if time.monotonic() > deadline:
                raise TimeoutError("the pipeline's nodes did not appear")
            time.sleep(0.05)
        time.sleep(0.5)
        for k in range(20):
            self.pub.publish(self.Float64(data=self.cable.wrist_angle_for_fold(0.05 * k)))
            time.sleep(0.02)
        while not self.recv["/grasp/verdict"]:
            self._check_alive()
            if time.monotonic() > deadline:
                raise TimeoutError("no verdict came back")
            time.sleep(0.05)
        time.sleep(0.5)

    def _check_alive(self) -> None:
        for p in self.procs.values():
            if not p.alive():
                raise RuntimeError(f"{p.name} exited with {p.proc.returncode}:\n{p.log()[-3000:]}")

    @staticmethod
    def folds(n: int, rate_hz: float, period_s: float = 2.0) -> np.ndarray:
        """Distinct folds: a triangle sweep open -> closed -> open every ``period_s``, each cycle shifted."""
        half = max(2, int(round(rate_hz * period_s / 2)))
        out = np.empty(n)
        for i in range(n):
            cyc, k = divmod(i, 2 * half)
            up = k < half
            x = k / half if up else (2 * half - k - 0.5) / half
            out[i] = 0.002 + 0.996 * x + 1e-6 * (cyc % 997) / 997
        return out

    def drive(self, rate_hz: float, seconds: float, settle_s: float = 1.5) -> RunResult:
        """Publish ``rate_hz * seconds`` distinct wrist angles at ``rate_hz``; collect the outputs."""
        n = int(round(rate_hz * seconds))
        folds = self.folds(n, rate_hz)
        angles = [self.cable.wrist_angle_for_fold(float(s)) for s in folds]
        expected = {}
        for i, a in enumerate(angles):
            s = self.cable.fold_from_wrist_angle(a).s
            expected[float(self.cable.joint_angles(s)[self.i_mcp])] = i
        with self.lock:
            for t in self.TOPICS:
                self.recv[t].clear()
            self.hand_mcp.clear()
        before = {name: proc_sample(p.proc.pid) for name, p in self.procs.items()}
        before["driver (this process)"] = self_sample()
        t_pub = np.zeros(n, dtype=np.int64)
        late = np.zeros(n)
        period = 1e9 / rate_hz
        msgs = [self.Float64(data=float(a)) for a in angles]
        clock = time.perf_counter_ns
        start = clock() + 20_000_000
        for i, m in enumerate(msgs):
            target = start + int(i * period)
            while True:
                d = target - clock()
                if d <= 0:
                    break
                if d > 300_000:
                    time.sleep((d - 200_000) * 1e-9)
            t = clock()
            late[i] = (t - target) * 1e-6
            t_pub[i] = t
            self.pub.publish(m)
        # wait until no more outputs arrive for these inputs (the node's timer keeps publishing others)
        last, quiet_since = -1, time.monotonic()
        while time.monotonic() - quiet_since < settle_s:
            time.sleep(0.1)
            with self.lock:
                first: dict = {}
                for k, q in self.hand_mcp.items():  # the first stamp per value: the timer repeats the last one
                    if float(q) in expected and q not in first:
                        first[q] = k
                keys = list(first.values())
                c = len(keys) + sum(k in self.recv[t] for t in self.TOPICS[1:] for k in keys)
            if c != last:
                last, quiet_since = c, time.monotonic()
            if len(keys) == n and c == n * len(self.TOPICS):
                break
        after = {name: proc_sample(p.proc.pid) for name, p in self.procs.items()}
        after["driver (this process)"] = self_sample()
        self._check_alive()
        with self.lock:
            recv = {t: {k: list(v) for k, v in d.items()} for t, d in self.recv.items()}
            mcp = dict(self.hand_mcp)
        stamp_of: list = [None] * n
        for key, q in mcp.items():
            i = expected.get(float(q))
            if i is not None and stamp_of[i] is None:
                stamp_of[i] = key
        res = RunResult(rate_hz, n, t_pub, stamp_of, recv,
                        {k: usage(before[k], after[k]) for k in before}, float(np.percentile(late, 99)))
        return res

    def close(self) -> dict[str, int]:
        import rclpy

        codes = {name: p.stop() for name, p in self.procs.items()}
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown()
        return codes


def stage_counts(r: RunResult) -> dict:
    """Per stage: inputs in, outputs for them, dropped, latency (ms, from the wrist-angle publish)."""
    keys = [k for k in r.stamp_of if k is not None]
    js = r.recv["/grasp/joint_states"]
    ver = r.recv["/grasp/verdict"]
    tips, gtips = r.recv["/hand/fingertips"], r.recv["/grasp/fingertips"]
    out = {}
    out["cable_node"] = {"in": r.n, "out": len(keys)}
    out["contact_node"] = {"in": len(keys), "out": sum(k in js for k in keys)}
    out["grasp_node"] = {"in": out["contact_node"]["out"], "out": sum(k in ver for k in keys if k in js)}
    # kinematics_node: one PoseArray per joint state, /hand/fingertips and /grasp/fingertips
    exp_k = sum(1 + (k in js) for k in keys)
    got_k = sum((k in tips) + (k in js and k in gtips) for k in keys)
    out["kinematics_node"] = {"in": exp_k, "out": got_k}
    lat = {"cable_node": "/hand/joint_states", "contact_node": "/grasp/joint_states",
           "grasp_node": "/grasp/verdict", "kinematics_node": "/hand/fingertips"}
    for stage, topic in lat.items():
        d = out[stage]
        d["dropped"] = d["in"] - d["out"]
        ms = r.latency_ms(topic)
        ms = ms[np.isfinite(ms)]
        d["latency_ms_median"] = float(np.median(ms)) if ms.size else math.nan
        d["latency_ms_p99"] = float(np.percentile(ms, 99)) if ms.size else math.nan
        d["latency_ms_max"] = float(np.max(ms)) if ms.size else math.nan
    return out
