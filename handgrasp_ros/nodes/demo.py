"""The main job (``make demo``): the node suite closes the hand on default objects in turn.

Starts cable_node, kinematics_node, contact_node, grasp_node and rerun_node as separate
processes, drives ``/hand/wrist_angle`` from open to a full fold for each object of
``config/demo.yaml`` (the object is swapped at run time through the nodes' object
parameters), reads the verdicts the suite publishes, stops every process it started, then
prints one table, writes ``out/handgrasp_demo.rrd`` (Rerun), ``out/handgrasp_demo.png`` (a
summary to look at without a viewer) and ``out/handgrasp_demo.json`` (the table's data).
Exits non-zero, with the reason, if a node fails.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from handgrasp_ros.nodes.process import NodeProcess
from handgrasp_ros.resources import share_dir, ycb_dir

NODES = ("cable_node", "kinematics_node", "contact_node", "grasp_node", "rerun_node")
#: Nodes whose object is swapped for each demo object.
OBJECT_NODES = ("contact_node", "grasp_node", "rerun_node")
OUT = Path("out")


class DemoError(Exception):
    """A node failed or did not answer; the demo stops with this reason."""


@dataclass
class ObjectRun:
    name: str
    spec: dict[str, Any]
    verdict: dict[str, str] = field(default_factory=dict)
    message: str = ""
    level: int = -1
    curve: list[tuple[float, float]] = field(default_factory=list)  # (fold, cable tension N)


def load_demo_config(path: Path, ycb_root: Path) -> tuple[dict, list[ObjectRun], list[str]]:
    cfg = yaml.safe_load(path.read_text())
    runs, skipped = [], []
    for entry in cfg["objects"]:
        spec = {k: v for k, v in entry.items() if k != "ycb"}
        name = spec.get("name", spec["shape"])
        if entry.get("ycb"):
            folder = ycb_root / spec["mesh_path"]
            if not folder.is_dir():
                skipped.append(name)
                continue
            spec["mesh_path"] = str(folder.resolve())
        runs.append(ObjectRun(name, spec))
    return cfg, runs, skipped


def parameter_values(spec: dict[str, Any]) -> dict[str, Any]:
    """Every object parameter (typed as declared) for one object spec: unset ones back to defaults."""
    from handgrasp_ros.nodes.object_params import OBJECT_PARAMETERS

    values = {}
    for name, default in OBJECT_PARAMETERS.items():
        v = spec.get(name, default)
        if isinstance(default, list):
            v = [float(x) for x in (v if isinstance(v, (list, tuple)) else [v] * len(default))]
        elif isinstance(default, float):
            v = float(v)
        elif isinstance(default, int):
            v = int(v)
        else:
            v = str(v)
        values[name] = v
    return values


class NodeProcesses:
    """The suite's node processes (``python -m handgrasp_ros.nodes.<node>``), stopped together."""

    def __init__(self, logs: Path) -> None:
        self.logs = logs
        self.procs: dict[str, NodeProcess] = {}

    def start(self, name: str, params: dict[str, Any]) -> None:
        args = [sys.executable, "-m", f"handgrasp_ros.nodes.{name}", "--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={_param_text(v)}"]
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.procs[name] = NodeProcess(name, args, env, self.logs / f"{name}.log")

    def check(self) -> None:
        for name, p in self.procs.items():
            if not p.alive():
                tail = p.log().strip().splitlines()[-5:]
                raise DemoError(f"{name} exited with code {p.proc.returncode}: " + " | ".join(tail))

    def stop(self, timeout: float = 10.0) -> dict[str, int]:
        for p in self.procs.values():  # all at once: each drains while the others stop
            p.interrupt()
        return {name: p.stop(timeout) for name, p in self.procs.items()}


def _param_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ",".join(_param_text(x) for x in v) + "]"
    if isinstance(v, str):
        return v if v else "''"
    return repr(v)


class DemoDriver:
    """The demo's own rclpy node: drives the wrist, swaps objects, collects verdicts."""

    def __init__(self, procs: NodeProcesses) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rcl_interfaces.srv import SetParametersAtomically
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64

        from handgrasp_ros import topics
        from handgrasp_ros.nodes.qos import STREAM

        rclpy.init()
        self.rclpy = rclpy
        self.procs = procs
        self.node = rclpy.create_node("handgrasp_demo")
        self.wrist = self.node.create_publisher(Float64, topics.WRIST_ANGLE, STREAM)
        self.Float64 = Float64
        self.fold_at: dict[tuple[int, int], float] = {}
        self.verdicts: list[Any] = []
        self.node.create_subscription(JointState, topics.JOINT_STATES, self._on_js, STREAM)
        self.accept = lambda v: True
        self.node.create_subscription(DiagnosticArray, topics.VERDICT, self._on_verdict, STREAM)
        self.param_clients = {n: self.node.create_client(SetParametersAtomically, f"/{n}/set_parameters_atomically")
                              for n in OBJECT_NODES}
        self.SetParametersAtomically = SetParametersAtomically

    def _on_verdict(self, msg) -> None:
        if self.accept(msg):
            self.verdicts.append(msg)

    def _on_js(self, msg) -> None:
        if "index_mcp" in msg.name:
            self.fold_at[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = msg.position[msg.name.index("index_mcp")] / (math.pi / 2)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            self.rclpy.spin_once(self.node, timeout_sec=min(left, 0.005))
            self.procs.check()

    def wait_until(self, what: str, cond, timeout: float) -> None:
        end = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > end:
                raise DemoError(f"timed out after {timeout:.0f} s waiting for {what}")
            self.spin_for(0.05)

    def set_object(self, values: dict[str, Any], timeout: float = 30.0) -> None:
        from rclpy.parameter import Parameter

        params = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        for name, client in self.param_clients.items():
            self.wait_until(f"{name}'s parameter service", lambda c=client: c.service_is_ready(), timeout)
            future = client.call_async(self.SetParametersAtomically.Request(parameters=params))
            self.wait_until(f"{name} to accept the object", future.done, timeout)
            res = future.result().result
            if not res.successful:
                raise DemoError(f"{name} refused object {values.get('name')}: {res.reason}")

    def publish_wrist(self, angle: float) -> None:
        self.wrist.publish(self.Float64(data=float(angle)))

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def run_object(driver: DemoDriver, run: ObjectRun, wrist_full: float, cfg: dict, index: int, total: int) -> None:
    driver.publish_wrist(0.0)
    driver.spin_for(0.3)
    driver.set_object(parameter_values(run.spec))
    t_switch = driver.node.get_clock().now().nanoseconds
    driver.spin_for(0.3)
    driver.verdicts.clear()
    # Nodes may still be working through messages of the previous object: a verdict counts
    # only when it names this object and answers a joint state stamped after the switch.
    driver.accept = lambda v: bool(v.status) and v.status[0].hardware_id == run.name and _stamp_ns(v) > t_switch
    rate = 100.0
    steps = int(cfg.get("ramp_seconds", 2.0) * rate)
    for k in range(steps + 1):
        driver.publish_wrist(wrist_full * k / steps)
        driver.spin_for(1.0 / rate)
        if k % 10 == 0 and sys.stdout.isatty():
            print(f"\r[{index}/{total}] {run.name:<14} fold {k / steps:4.2f}  verdicts {len(driver.verdicts):4d}", end="", flush=True)
    driver.spin_for(cfg.get("hold_seconds", 0.4))
    # The verdict of the closed hand: one answering a joint state stamped after the hold.
    t_closed = driver.node.get_clock().now().nanoseconds
    driver.wait_until(f"a verdict for {run.name} closed", lambda: bool(driver.verdicts) and _stamp_ns(driver.verdicts[-1]) >= t_closed, 20.0)
    last = driver.verdicts[-1].status[0]
    run.verdict = {kv.key: kv.value for kv in last.values}
    run.message = last.message
    run.level = last.level[0] if isinstance(last.level, (bytes, bytearray)) else int(last.level)
    print(("\r" if sys.stdout.isatty() else "") + f"[{index}/{total}] {run.name:<14} closed: "
          f"{len(driver.verdicts)} verdicts, last: {run.message[:60]}", flush=True)
    for v in driver.verdicts:
        st = v.status[0]
        fold = driver.fold_at.get((v.header.stamp.sec, v.header.stamp.nanosec))
        tension = float({kv.key: kv.value for kv in st.values}.get("cable_tension_N", "nan"))
        if fold is not None:
            run.curve.append((fold, tension))


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def table_rows(runs: list[ObjectRun], limit_N: float) -> list[dict[str, Any]]:
    rows = []
    for r in runs:
        v = r.verdict
        tension = float(v.get("cable_tension_N", "nan"))
        eps = float(v.get("epsilon", "nan"))
        rows.append({
            "object": r.name, "mass_kg": float(v.get("mass_kg", "nan")), "contacts": int(v.get("contacts", 0)),
            "holds": v.get("holds") == "true", "force_closure": v.get("force_closure") == "true",
            "epsilon": None if math.isnan(eps) else eps,
            "cable_tension_N": None if math.isnan(tension) else tension,
            "percent_of_limit": None if math.isnan(tension) else 100.0 * tension / limit_N,
            "reason": r.message,
        })
    return rows


def format_rows(rows: list[dict[str, Any]], limit_N: float) -> str:
    head = f"{'object':<14} {'mass kg':>7} {'contacts':>8} {'holds':>5} {'closure':>7} {'epsilon':>8} {'tension N':>9} {'% limit':>7}"
    lines = [head, "-" * len(head)]
    for r in rows:
        eps = "-" if r["epsilon"] is None else f"{r['epsilon']:.4f}"
        t = "-" if r["cable_tension_N"] is None else f"{r['cable_tension_N']:.2f}"
        pct = "-" if r["percent_of_limit"] is None else f"{r['percent_of_limit']:.0f}%"
        lines.append(f"{r['object']:<14} {r['mass_kg']:7.3f} {r['contacts']:8d} {'yes' if r['holds'] else 'no':>5} "
                     f"{'yes' if r['force_closure'] else 'no':>7} {eps:>8} {t:>9} {pct:>7}")
    lines.append(f"(% limit: of the wearer's fatigue-free cable force, {limit_N:.0f} N)")
    for r in rows:
        lines.append(f"  {r['object']}: {r['reason']}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    t_start = time.monotonic()
    root = share_dir()
    ycb_root = ycb_dir()
    cfg, runs, skipped = load_demo_config(root / "config" / "demo.yaml", ycb_root)
    OUT.mkdir(exist_ok=True)
    logs = OUT / "logs"
    logs.mkdir(exist_ok=True)
    rrd = OUT / "handgrasp_demo.rrd"
    if rrd.exists():
        rrd.unlink()
    grasp_params = {"gravity_direction": [float(x) for x in cfg["gravity_direction"]], "mu": float(cfg["mu"]),
                    "wearer_max_cable_force_N": float(cfg["wearer_max_cable_force_N"]),
                    "fatigue_free_fraction": float(cfg["fatigue_free_fraction"])}
    first = parameter_values(runs[0].spec)
    procs = NodeProcesses(logs)
    print(f"starting {', '.join(NODES)} (logs in {logs}/)")
    if skipped:
        print(f"skipping {', '.join(skipped)}: {ycb_root} is absent")
    driver = None
    try:
        procs.start("cable_node", {})
        procs.start("kinematics_node", {})
        procs.start("contact_node", first)
        procs.start("grasp_node", {**first, **grasp_params})
        procs.start("rerun_node", {**first, "save": str(rrd.resolve()), "mu": float(cfg["mu"])})
        driver = DemoDriver(procs)
        from handgrasp_ros.hand.cable import CableModel
        from handgrasp_ros.hand.config import load_hand_config

        wrist_full = CableModel(load_hand_config()).wrist_angle_for_fold(1.0)
        for i, run in enumerate(runs, 1):
            run_object(driver, run, wrist_full, cfg, i, len(runs))
        driver.publish_wrist(0.0)
        driver.spin_for(0.2)
    except DemoError as e:
        print(f"\ndemo: error: {e}", file=sys.stderr)
        procs.stop()
        return 1
    except KeyboardInterrupt:
        procs.stop()
        return 130
    finally:
        if driver is not None:
            driver.close()
    codes = procs.stop()
    failed = {n: c for n, c in codes.items() if c not in (0, -signal.SIGINT)}
    if failed:
        print(f"demo: error: nodes exited with errors: {failed} (see {logs}/)", file=sys.stderr)
        return 1
    limit = cfg["wearer_max_cable_force_N"] * cfg["fatigue_free_fraction"]
    rows = table_rows(runs, limit)
    print(format_rows(rows, limit))
    (OUT / "handgrasp_demo.json").write_text(json.dumps({"rows": rows, "curves": {r.name: r.curve for r in runs},
                                                         "objects": {r.name: r.spec for r in runs},
                                                         "settings": grasp_params}, indent=1))
    png = OUT / "handgrasp_demo.png"
    from handgrasp_ros.viz.summary_png import write_summary

    write_summary(png, runs, cfg)
    print(f"Rerun recording: {rrd.resolve()}  (rerun {rrd})")
    print(f"summary picture: {png.resolve()}")
    print(f"table data:      {(OUT / 'handgrasp_demo.json').resolve()}")
    print(f"demo wall time:  {time.monotonic() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
