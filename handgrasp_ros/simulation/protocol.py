"""Does the grasp hold when the hand's own mechanism holds it? The protocol of the dynamic check.

:func:`simulate_grasp` runs, on the model of :func:`~handgrasp_ros.simulation.mjcf.build_model`:

1. **hold**: the object is welded at its pose (as a person presents it), each finger starts
   ``approach_fold`` (0.05) short of the fold given in ``start_folds`` (the suite's first contacts:
   the fingers arrive slowly, without an impact that would lock spurious internal forces into the
   soft contacts), or open (``s = 0``) when none is given;
2. **close**: every cable pulls ``close_pull_N`` (1 N) for ``close_s`` (0.3 s): each finger folds
   until its links touch the object (or reach their limits); a tendon finger (``finger_model:
   tendon``) pulls at least :data:`TENDON_CLOSE_FACTOR` x its return cords' tension at the full
   fold, or its springs would hold it short of the object;
3. **pull**: each cable ramps linearly to its tension ``T_i`` over ``ramp_s`` (0.2 s), then holds it
   for ``settle_s`` (0.05 s);
4. **release**: the weld is switched off and the object is free under gravity for ``hold_s``
   (2 s), every cable still pulling ``T_i``.

The object is **held** when, at the end, its centre of mass has moved less than
``max_displacement_m`` (1 cm) and it has turned less than ``max_rotation_rad`` (0.1 rad) from
where it was at release. ``creep_m_per_s`` is the mean speed of the centre of mass over the last
``creep_window_s`` (0.5 s): a held object that still creeps is reported as such. Palm frame, SI.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from handgrasp_ros.exceptions import SimulationError
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.body import GraspObject
from handgrasp_ros.simulation.mjcf import SimModel, SimOptions, build_model

#: A tendon finger closes with at least this multiple of its ``return_tension_N`` (the tendon's
#: tension at the free finger's full fold).
TENDON_CLOSE_FACTOR: float = 1.5


@dataclass(frozen=True)
class Protocol:
    """Phases (s), pulls (N) and thresholds of the dynamic check (module doc)."""

    close_pull_N: float = 1.0
    approach_fold: float = 0.05
    close_s: float = 0.3
    ramp_s: float = 0.2
    settle_s: float = 0.05
    hold_s: float = 2.0
    max_displacement_m: float = 0.01
    max_rotation_rad: float = 0.1
    creep_window_s: float = 0.5
    #: frames recorded per second for a recording (0: none)
    record_hz: float = 0.0


@dataclass(frozen=True)
class SimContact:
    """A contact at the end of the simulation: the hand link, the point (m, palm frame) and the
    force the hand applies to the object (N, palm frame)."""

    link: str
    point: tuple[float, float, float]
    force: tuple[float, float, float]

    @property
    def normal_force_N(self) -> float:
        return float(np.linalg.norm(self.force))


@dataclass(frozen=True)
class SimulationResult:
    """What the dynamic check saw.

    Attributes:
        held: the object stayed (moved < ``max_displacement_m`` and turned < ``max_rotation_rad``).
        displacement_m: the centre of mass's distance from its place at release, at the end, m.
        rotation_rad: the object's rotation from its orientation at release, at the end, rad.
        creep_m_per_s: mean speed of the centre of mass over the last ``creep_window_s``, m/s.
        tensions_N: the cable tension each finger pulled after the ramp, N.
        folds: each finger's fold at the end (its MCP angle over ``dtheta_mcp/ds``).
        contacts: hand-object contacts at the end.
        reason: one line: held, or how it was lost.
        wall_s: wall time of the simulation, s.
        frames: on request, ``(t, object pose 4x4, joint angles)`` per recorded instant.
        notes: what the model approximated.
    """

    held: bool
    displacement_m: float
    rotation_rad: float
    creep_m_per_s: float
    tensions_N: dict[str, float]
    folds: dict[str, float]
    contacts: tuple[SimContact, ...]
    reason: str
    wall_s: float
    frames: list = field(default_factory=list, repr=False)
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        """JSON-ready (no frames)."""
        return {
            "held": self.held, "reason": self.reason, "displacement_m": self.displacement_m,
            "rotation_rad": self.rotation_rad, "creep_m_per_s": self.creep_m_per_s,
            "tensions_N": self.tensions_N, "folds": self.folds,
            "contacts": [{"link": c.link, "point_m": list(c.point), "force_N": list(c.force)} for c in self.contacts],
            "wall_s": self.wall_s, "notes": list(self.notes),
        }


def _rotation_angle(R: np.ndarray) -> float:
    return float(math.acos(max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) / 2.0))))


def _contacts(sim: SimModel, data) -> tuple[SimContact, ...]:
    import mujoco

    out = []
    f6 = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if g1 in sim.object_geoms and g2 in sim.hand_geoms:
            hand, sign = g2, -1.0  # the force on geom1 (object) from geom2 is minus the force on geom2
        elif g2 in sim.object_geoms and g1 in sim.hand_geoms:
            hand, sign = g1, 1.0
        else:
            continue
        mujoco.mj_contactForce(sim.model, data, i, f6)
        frame = np.asarray(c.frame).reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
        f_world = frame.T @ f6[:3]  # force of geom1 on geom2, world = palm frame
        out.append(SimContact(sim.hand_geoms[hand], tuple(float(v) for v in c.pos), tuple(float(v) for v in sign * f_world)))
    return tuple(out)


def simulate_grasp(kin: HandKinematics, obj: GraspObject, tensions_N: Mapping[str, float],
                   options: SimOptions = SimOptions(), protocol: Protocol = Protocol(),
                   sim: SimModel | None = None, start_folds: Mapping[str, float] | None = None) -> SimulationResult:
    """Run the protocol of the module doc on ``obj`` at its pose with cable tensions ``tensions_N``.

    Args:
        kin: the hand (its config and generated URDF build the model).
        obj: the object at its pose (palm frame).
        tensions_N: per finger the cable tension after the ramp, N (>= 0; a finger not named
            keeps the closing pull).
        options: the model's settings (friction, gravity, step); ignored when ``sim`` is given.
        protocol: phases and thresholds.
        sim: a model already built for this hand and object (saves ~10 ms).
        start_folds: per finger the fold near which it starts (``approach_fold`` short of it).

    Raises :class:`SimulationError` for a bad tension or what the model cannot simulate.
    """
    import mujoco

    t_wall = time.perf_counter()
    for f, T in tensions_N.items():
        if f not in kin.config.finger_names:
            raise SimulationError(f"unknown finger {f!r} in the tensions (known: {', '.join(kin.config.finger_names)})")
        if not (math.isfinite(float(T)) and float(T) >= 0.0):
            raise SimulationError(f"the cable tension of {f} must be finite and >= 0 N, got {T}")
    sim = sim if sim is not None else build_model(kin, obj, options)
    m = sim.model
    d = mujoco.MjData(m)
    for f in kin.config.fingers:
        s0 = max(0.0, float((start_folds or {}).get(f.name, 0.0)) - protocol.approach_fold)
        for name, rate in zip(f.joint_names, f.joint_per_fold):
            d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = s0 * float(rate)
    mujoco.mj_forward(m, d)
    dt = float(m.opt.timestep)
    T_close = np.full(len(sim.fingers), protocol.close_pull_N)
    if kin.config.finger_model == "tendon":
        T_close = np.maximum(T_close, [TENDON_CLOSE_FACTOR * kin.config.finger(f).return_tension_N for f in sim.fingers])
    T_final = np.array([float(tensions_N.get(f, protocol.close_pull_N)) for f in sim.fingers])
    frames: list = []
    record_every = int(round(1.0 / (protocol.record_hz * dt))) if protocol.record_hz > 0 else 0

    def run(seconds: float, ctrl_from=None, ctrl_to=None, chunks: int = 1, trace: list | None = None) -> None:
        n = max(1, int(round(seconds / dt)))
        per = max(1, n // chunks)
        done = 0
        while done < n:
            k = min(per, n - done)
            if ctrl_from is not None:
                a = (done + k) / n
                d.ctrl[:] = (1 - a) * ctrl_from + a * ctrl_to
            if record_every:
                for _ in range(k):
                    mujoco.mj_step(m, d)
                    if int(round(d.time / dt)) % record_every == 0:
                        frames.append(_frame(sim, d))
            else:
                mujoco.mj_step(m, d, nstep=k)
            done += k
            if trace is not None:
                trace.append((float(d.time), np.array(d.xipos[sim.object_body])))
            if not np.isfinite(d.qpos).all():
                raise SimulationError("the simulation diverged (non-finite state)")

    d.ctrl[:] = T_close
    run(protocol.close_s)
    run(protocol.ramp_s, T_close, T_final, chunks=20)
    d.ctrl[:] = T_final
    run(protocol.settle_s)
    p0 = np.array(d.xipos[sim.object_body])
    R0 = np.array(d.xmat[sim.object_body]).reshape(3, 3)
    d.eq_active[sim.weld] = 0
    trace: list = []
    run(protocol.hold_s, chunks=max(1, int(protocol.hold_s / 0.05)), trace=trace)
    p1 = np.array(d.xipos[sim.object_body])
    R1 = np.array(d.xmat[sim.object_body]).reshape(3, 3)
    disp = float(np.linalg.norm(p1 - p0))
    rot = _rotation_angle(R0.T @ R1)
    t_end = trace[-1][0]
    earlier = [p for t, p in trace if t <= t_end - protocol.creep_window_s + 1e-9]
    creep = float(np.linalg.norm(p1 - earlier[-1]) / protocol.creep_window_s) if earlier else float("nan")
    held = disp < protocol.max_displacement_m and rot < protocol.max_rotation_rad
    contacts = _contacts(sim, d)
    if held:
        reason = f"held: moved {1e3 * disp:.2f} mm, turned {rot:.3f} rad in {protocol.hold_s:g} s"
    else:
        lost = next((t for t, p in trace if np.linalg.norm(p - p0) >= protocol.max_displacement_m), None)
        when = f"moved {protocol.max_displacement_m * 1e3:g} mm {lost - trace[0][0] + 0.05:.2f} s after release; " if lost else ""
        reason = f"dropped: {when}moved {1e3 * disp:.1f} mm, turned {rot:.2f} rad in {protocol.hold_s:g} s"
    folds = {}
    for f in kin.config.fingers:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f.joint_names[0])
        folds[f.name] = float(d.qpos[m.jnt_qposadr[jid]]) / float(f.joint_per_fold[0])
    return SimulationResult(held=held, displacement_m=disp, rotation_rad=rot, creep_m_per_s=creep,
                            tensions_N={f: float(t) for f, t in zip(sim.fingers, T_final)}, folds=folds,
                            contacts=contacts, reason=reason, wall_s=time.perf_counter() - t_wall,
                            frames=frames, notes=tuple(sim.notes))


def _frame(sim: SimModel, d) -> tuple:
    pose = np.eye(4)
    pose[:3, :3] = np.array(d.xmat[sim.object_body]).reshape(3, 3)
    pose[:3, 3] = np.array(d.xpos[sim.object_body])
    return float(d.time), pose, np.array(d.qpos[:-7])
