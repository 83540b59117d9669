"""The main job (``make demo``): the node suite closes the hand on default objects in turn.

Starts the nodes of ``launch/handgrasp.launch.xml`` (cable_node, kinematics_node,
contact_node, grasp_node, rerun_node; read by :mod:`handgrasp_ros.tools.launch_file`) as
separate processes, drives ``/hand/wrist_angle`` from open to a full fold for each object of
``config/demo.yaml`` (the object is swapped at run time through contact_node's object
parameters; grasp_node and rerun_node follow it), reads the verdicts the suite publishes, stops every process it started, then
prints one table, writes ``out/handgrasp_demo.rrd`` (Rerun), ``out/handgrasp_demo.png`` (a
summary to look at without a viewer) and ``out/handgrasp_demo.json`` (the table's data).
Exits non-zero, with the reason, if a node fails.
"""

from __future__ import annotations

import dataclasses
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

from handgrasp_ros.hand.config import FINGER_NAMES
from handgrasp_ros.resources import share_dir, ycb_dir
from handgrasp_ros.tools.launch_file import LaunchNode, read_launch_file
from handgrasp_ros.tools.process import NodeProcess
from handgrasp_ros.tools.service_call import call_until_answered

#: The node that owns the object: it is swapped there for each demo object; grasp_node and
#: rerun_node follow it (``object_source``).
OBJECT_NODES = ("contact_node",)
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
    plan: dict[str, Any] = field(default_factory=dict)  # the planner's answer when the pose was planned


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


def plan_poses(runs: list[ObjectRun], cfg: dict, budget: int = 250) -> None:
    """Plan the pose of every object given without one (handgrasp_ros.planning, the demo's settings).

    The best candidate's pose goes into the object's spec (position and orientation_rpy, so the
    nodes and the table use it); ``run.plan`` keeps its tension, hold probability, the reason and
    every candidate (pose, tension) for the recording.
    """
    from handgrasp_ros.hand.config import load_hand_config
    from handgrasp_ros.kinematics import HandKinematics
    from handgrasp_ros.objects.spec import load_object
    from handgrasp_ros.planning import plan_grasps
    from handgrasp_ros.settings import GraspSettings

    todo = [r for r in runs if "position" not in r.spec]
    if not todo:
        return
    settings = GraspSettings(gravity_direction=tuple(float(x) for x in cfg["gravity_direction"]), mu=float(cfg["mu"]),
                             wearer_max_cable_force_N=float(cfg["wearer_max_cable_force_N"]),
                             fatigue_free_fraction=float(cfg["fatigue_free_fraction"]))
    kin = HandKinematics(load_hand_config())
    for run in todo:
        plan = plan_grasps(kin, load_object(run.spec), settings, budget)
        best = plan.best
        if best is None:
            raise DemoError(f"{run.name}: the planner found no pose at all: {plan.reason}")
        d = best.to_dict()
        run.spec["position"] = d["position_m"]
        run.spec["orientation_rpy"] = d["rpy_rad"]
        run.plan = {"holds": plan.holds, "reason": plan.reason, "tension_N": d["cable_tension_N"],
                    "hold_probability": d["hold_probability"], "time_s": plan.time_s,
                    "evaluations": plan.evaluations + plan.robust_evaluations,
                    "candidates": [{"pose": c.pose.tolist(), "tension_N": c.to_dict()["cable_tension_N"],
                                    "holds": c.holds} for c in plan.candidates]}
        pos = " ".join(f"{v:+.4f}" for v in d["position_m"])
        rpy = " ".join(f"{v:+.3f}" for v in d["rpy_rad"])
        hp = "-" if d["hold_probability"] is None else f"{d['hold_probability']:.2f}"
        print(f"planned {run.name:<14} position {pos} m, rpy {rpy} rad: P(hold) {hp}, {plan.reason} "
              f"({plan.evaluations + plan.robust_evaluations} evaluations, {plan.time_s:.2f} s)", flush=True)


def write_plan_recording(path: Path, runs: list[ObjectRun], limit_N: float) -> Path | None:
    """A Rerun recording of every planned object's candidates: the object's mesh at each candidate
    pose (palm frame), coloured by tension (green: none, red: the fatigue-free limit or more; grey:
    does not hold). None when no pose was planned."""
    planned = [r for r in runs if r.plan]
    if not planned:
        return None
    import numpy as np

    from handgrasp_ros.objects.spec import load_object
    from handgrasp_ros.viz.rerun_sdk import rr

    rec = rr.RecordingStream("handgrasp_plans")
    for run in planned:
        mesh = load_object(run.spec).display_mesh
        v = np.asarray(mesh.vertices, dtype=np.float32)
        f = np.asarray(mesh.faces, dtype=np.uint32)
        for i, c in enumerate(run.plan["candidates"]):
            t = c["tension_N"]
            if t is None or not c["holds"]:
                colour = [128, 128, 128, 90]
            else:
                x = min(1.0, max(0.0, t / limit_N))
                colour = [int(255 * x), int(255 * (1 - x)), 40, 160 if i else 255]
            T = np.asarray(c["pose"], dtype=float)
            entity = f"plan/{run.name}/candidate_{i + 1:02d}"
            rec.log(entity, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
            rec.log(entity, rr.Mesh3D(vertex_positions=v, triangle_indices=f, albedo_factor=colour), static=True)
            rec.log(f"{entity}/label", rr.TextDocument(
                f"{run.name} #{i + 1}: " + ("does not hold" if t is None or not c["holds"] else f"{t:.2f} N")), static=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec.save(str(path))
    rec.flush()
    return path


def parameter_values(spec: dict[str, Any]) -> dict[str, Any]:
    """Every object parameter (typed as declared) for one object spec: unset ones back to defaults."""
    from handgrasp_ros.nodes.object_params import OBJECT_UNSET

    values = {}
    for name, default in OBJECT_UNSET.items():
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
    """The suite's node processes, stopped together: each ``<node>`` of the launch file run as
    ``python -m handgrasp_ros.nodes.<exec>`` with the file's params files and params."""

    def __init__(self, logs: Path) -> None:
        self.logs = logs
        self.procs: dict[str, NodeProcess] = {}

    def start(self, node: LaunchNode, params: dict[str, Any]) -> None:
        """Start ``node`` with ``params`` set after the launch file's (``-p``, they win)."""
        args = [sys.executable, "-m", node.module, *node.ros_args(params)]
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.procs[node.name] = NodeProcess(node.name, args, env, self.logs / f"{node.name}.log")

    def check(self) -> None:
        for name, p in self.procs.items():
            if not p.alive():
                tail = p.log().strip().splitlines()[-5:]
                raise DemoError(f"{name} exited with code {p.proc.returncode}: " + " | ".join(tail))

    def stop(self, timeout: float = 10.0) -> dict[str, int]:
        for p in self.procs.values():  # all at once: each drains while the others stop
            p.interrupt()
        return {name: p.stop(timeout) for name, p in self.procs.items()}


class DemoDriver:
    """The demo's own rclpy node: drives the wrist, swaps objects, collects verdicts."""

    def __init__(self, procs: NodeProcesses, index_fold_to_mcp: float) -> None:
        """``index_fold_to_mcp``: the index MCP angle of a full fold, rad (hand config's cam)."""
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
        self.index_fold_to_mcp = float(index_fold_to_mcp)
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
            # the fold s of theta_mcp = fold_to_mcp s (the hand config's cam), for the tension curve
            theta = msg.position[msg.name.index("index_mcp")]
            self.fold_at[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = theta / self.index_fold_to_mcp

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
            try:  # the same values again while unanswered: idempotent
                res = call_until_answered(client, self.SetParametersAtomically.Request(parameters=params),
                                          timeout, wait=self.spin_for).result
            except TimeoutError:
                raise DemoError(f"timed out after {timeout:.0f} s waiting for {name} to accept the object") from None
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
        tension = _required_tension({kv.key: kv.value for kv in st.values})
        if fold is not None:
            run.curve.append((fold, tension))


def _required_tension(values: dict[str, str]) -> float:
    """The least cable tension of the forces that balance gravity, N, also over the limit (the
    verdict's ``required_cable_tension_N``; ``cable_tension_N`` is NaN whenever it cannot hold)."""
    return float(values.get("required_cable_tension_N", values.get("cable_tension_N", "nan")))


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def table_rows(runs: list[ObjectRun], limit_N: float) -> list[dict[str, Any]]:
    rows = []
    for r in runs:
        v = r.verdict
        tension = _required_tension(v)
        eps = float(v.get("epsilon", "nan"))
        rows.append({
            "object": r.name, "mass_kg": float(v.get("mass_kg", "nan")), "contacts": int(v.get("contacts", 0)),
            "holds": v.get("holds") == "true", "force_closure": v.get("force_closure") == "true",
            "epsilon": None if math.isnan(eps) else eps,
            "cable_tension_N": None if math.isnan(tension) else tension,
            "percent_of_limit": None if math.isnan(tension) else 100.0 * tension / limit_N,
            "reason": r.message,
            "pose": "planned" if r.plan else "given",
            "position_m": [float(x) for x in r.spec.get("position", (0.0, 0.0, 0.0))],
            "orientation_rpy": [float(x) for x in r.spec.get("orientation_rpy", (0.0, 0.0, 0.0))],
            "hold_probability": r.plan.get("hold_probability"),
            "planned_tension_N": r.plan.get("tension_N"),
            "normal_force_N": _per_finger(v, "normal_force_"),
            "finger_tension_N": _per_finger(v, "cable_tension_"),
        })
    return rows


def simulate_rows(runs: list[ObjectRun], rows: list[dict[str, Any]], cfg: dict) -> None:
    """The dynamic check of every demo grasp (:mod:`handgrasp_ros.simulation`), as a column: a
    grasp the verdict says holds is simulated at the pull the verdict reports, one it says cannot
    hold at the wearer's maximum pull; ``row["simulation"]`` is ``held`` or ``dropped``. And the
    verdict on the forces the hand produces (:mod:`handgrasp_ros.holding`, the hand's
    transmission) beside it, with its own dynamic check: ``row["produced"]`` (its reason code,
    ``produced_pull_N`` the pull it tells where it holds) and ``row["produced_simulation"]``."""
    from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
    from handgrasp_ros.holding import judged_by_produced_forces
    from handgrasp_ros.kinematics import HandKinematics
    from handgrasp_ros.objects.spec import load_object
    from handgrasp_ros.simulation.grasp_check import simulate_evaluation

    kin = HandKinematics()
    settings = GraspSettings(gravity_direction=tuple(float(x) for x in cfg["gravity_direction"]), mu=float(cfg["mu"]),
                             wearer_max_cable_force_N=float(cfg["wearer_max_cable_force_N"]),
                             fatigue_free_fraction=float(cfg["fatigue_free_fraction"]))
    for run, row in zip(runs, rows):
        ev = evaluate_grasp(kin, load_object(run.spec), settings)
        pull = None if row["holds"] else settings.wearer_max_cable_force_N
        pull_N, sim = simulate_evaluation(kin, ev, pull)
        row["simulation"] = "held" if sim.held else "dropped"
        row["simulation_pull_N"] = pull_N
        row["simulation_displacement_m"] = sim.displacement_m
        produced = settings.with_(stability="produced")
        ev_p = dataclasses.replace(ev, settings=produced,
                                   result=judged_by_produced_forces(kin, ev.object, ev.angles, ev.result, produced))
        hv = ev_p.result.holding
        row["produced"], row["produced_pull_N"] = hv.reason_code.value, hv.pull_N if hv.holds else None
        _, sim_p = simulate_evaluation(kin, ev_p)  # at the pull it tells, or the wearer's maximum
        row["produced_simulation"] = "held" if sim_p.held else "dropped"


def _per_finger(values: dict[str, str], prefix: str) -> dict[str, float]:
    """finger -> the verdict's ``<prefix><finger>_N`` (N): the per-finger normal forces and
    tensions grasp_node published (:func:`handgrasp_ros.grasp.finger_wrenches.finger_loads`)."""
    out = {}
    for key, text in values.items():
        if key.startswith(prefix) and key.endswith("_N"):
            finger = key[len(prefix):-2]
            if finger in FINGER_NAMES or finger == "palm":
                out[finger] = float(text)
    return out


def format_rows(rows: list[dict[str, Any]], limit_N: float) -> str:
    head = (f"{'object':<14} {'mass kg':>7} {'contacts':>8} {'holds':>5} {'closure':>7} {'epsilon':>8} {'tension N':>9} "
            f"{'% limit':>7} {'pose':>7} {'P(hold)':>7} {'simulated':>9} {'produced':>9} {'simulated':>9}  "
            "position m (palm frame)")
    lines = [head, "-" * len(head)]
    for r in rows:
        eps = "-" if r["epsilon"] is None else f"{r['epsilon']:.4f}"
        t = "-" if r["cable_tension_N"] is None else f"{r['cable_tension_N']:.2f}"
        pct = "-" if r["percent_of_limit"] is None else f"{r['percent_of_limit']:.0f}%"
        hp = "-" if r.get("hold_probability") is None else f"{r['hold_probability']:.2f}"
        pos = " ".join(f"{x:+.4f}" for x in r.get("position_m", ()))
        prod = "-" if "produced" not in r else ("no" if r["produced_pull_N"] is None else f"{r['produced_pull_N']:.2f} N")
        lines.append(f"{r['object']:<14} {r['mass_kg']:7.3f} {r['contacts']:8d} {'yes' if r['holds'] else 'no':>5} "
                     f"{'yes' if r['force_closure'] else 'no':>7} {eps:>8} {t:>9} {pct:>7} {r.get('pose', 'given'):>7} "
                     f"{hp:>7} {r.get('simulation', '-'):>9} {prod:>9} {r.get('produced_simulation', '-'):>9}  {pos}")
    lines.append(f"(% limit: of the wearer's fatigue-free cable force, {limit_N:.0f} N; pose planned by "
                 "handgrasp_ros.planning where config/demo.yaml gives none; P(hold): its hold probability;\n"
                 " simulated: the dynamic check (MuJoCo) at the reported pull, or at the wearer's maximum where it "
                 "cannot hold;\n produced: the verdict on the forces the hand produces through its transmission, the "
                 "pull it tells the wearer or no, and its dynamic check)")
    for r in rows:
        lines.append(f"  {r['object']}: {r['reason']}")
        normal, tension = r.get("normal_force_N") or {}, r.get("finger_tension_N") or {}
        if normal or tension:
            per = ", ".join(f"{f} {normal[f]:.2f}" + (f" / {tension[f]:.2f}" if f in tension else "")
                            for f in (*FINGER_NAMES, "palm") if f in normal)
            lines.append(f"    normal force N / cable tension N per finger: {per}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    t_start = time.monotonic()
    root = share_dir()
    ycb_root = ycb_dir()
    cfg, runs, skipped = load_demo_config(root / "config" / "demo.yaml", ycb_root)
    OUT.mkdir(exist_ok=True)
    try:
        plan_poses(runs, cfg)
    except DemoError as e:
        print(f"demo: error: {e}", file=sys.stderr)
        return 1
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
    # grasp_planner_node stays off: the demo's poses are planned above, in this process, before the
    # suite starts (the first object's planned pose is a start-up parameter of the nodes).
    suite = read_launch_file().nodes({"rerun": "true", "rerun_save": str(rrd.resolve()), "planner": "false"})
    print(f"starting {', '.join(n.name for n in suite)} (logs in {logs}/)")
    if skipped:
        print(f"skipping {', '.join(skipped)}: {ycb_root} is absent")
    driver = None
    try:
        overrides = {"contact_node": first, "grasp_node": {**first, **grasp_params},
                     "rerun_node": {**first, "mu": float(cfg["mu"])}}
        for node in suite:
            procs.start(node, overrides.get(node.name, {}))
        from handgrasp_ros.hand.cable import CableModel
        from handgrasp_ros.hand.config import load_hand_config

        hand = load_hand_config()
        driver = DemoDriver(procs, hand.finger("index").fold_to_mcp)
        wrist_full = CableModel(hand).wrist_angle_for_fold(1.0)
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
    simulate_rows(runs, rows, cfg)
    print(format_rows(rows, limit))
    plans_rrd = write_plan_recording(OUT / "handgrasp_plans.rrd", runs, limit)
    png = OUT / "handgrasp_demo.png"
    from handgrasp_ros.viz.summary_png import write_summary

    png_candidates = write_summary(png, runs, cfg)
    (OUT / "handgrasp_demo.json").write_text(json.dumps({"rows": rows, "curves": {r.name: r.curve for r in runs},
                                                         "objects": {r.name: r.spec for r in runs},
                                                         "plans": {r.name: r.plan for r in runs if r.plan},
                                                         "png_candidates": png_candidates,
                                                         "settings": grasp_params}, indent=1))
    print(f"Rerun recording: {rrd.resolve()}  (rerun {rrd})")
    if plans_rrd is not None:
        print(f"planned poses:   {plans_rrd.resolve()}  (every candidate, coloured by tension)")
    print(f"summary picture: {png.resolve()}")
    print(f"table data:      {(OUT / 'handgrasp_demo.json').resolve()}")
    print(f"demo wall time:  {time.monotonic() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
