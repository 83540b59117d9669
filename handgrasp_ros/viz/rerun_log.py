"""Rerun logging of the hand, the object and the grasp (core: no rclpy).

:class:`GraspRecorder` wraps one ``rr.RecordingStream`` (application id ``handgrasp_ros``).
Geometry is logged once, as static meshes in each body's own frame; every frame after that
only sends transforms, points, arrows and scalars, so a 100 Hz stream stays small.

Frames and units: the entity root ``/`` is the ``palm`` frame (x toward the fingertips, y
toward the thumb, z out of the back of the hand), metres. Everything under ``grasp/`` and
``hand/fingertips`` is in palm coordinates. Time: one timeline ``time`` (a timestamp
timeline by default, following the message stamps; ``time_kind="duration"`` for seconds
from zero); every ``log_*`` method takes ``t`` as float seconds, integer nanoseconds
wrapped in :class:`Nanos`, or anything with ``sec``/``nanosec`` (a ROS stamp), exactly.

Entity paths
------------

=============================  =================  ==========================================
entity                         archetype          content
=============================  =================  ==========================================
``hand/<link>``                Mesh3D (static)    link geometry in the link frame: capsule of
                                                  the link length along local +x from the
                                                  joint, radius ``link_radii``; ``hand/palm``
                                                  is the ``palm_size`` box centred at the palm
                                                  origin (or the config's link mesh file)
``hand/<link>``                Transform3D        palm <- link, from forward kinematics, per frame
                                                  (translation + quaternion xyzw)
``hand/fingertips``            Points3D           fingertip positions (palm frame, m), order
                                                  thumb index middle ring pinky, labelled
``kinematics/fingertips``      Points3D           fingertips as published on /hand/fingertips
                                                  (rerun_node only; a cross-check of FK)
``object``                     Mesh3D (static)    the object's display mesh, object frame
``object``                     Transform3D        palm <- object, logged when the pose changes
``object/centroid``            Points3D (static)  centre of mass, object frame
``grasp/contacts``             Points3D           contact points on the object surface, labelled
                                                  by link
``grasp/normals``              Arrows3D           inward unit normals drawn 0.015 m long, ending
                                                  at the contact point (origin = p - 0.015 n)
``grasp/cones``                LineStrips3D       friction cone of each contact as 2m segments:
                                                  its m pyramid edges (the grasp analysis'
                                                  inscribed pyramid, coefficient mu) then the m
                                                  rim segments, 0.015 m high, apex
                                                  at the contact, opening outward (the lines of
                                                  action of the admissible forces)
``grasp/forces``               Arrows3D           contact force applied to the object, 0.01 m per N
                                                  (``FORCE_SCALE_M_PER_N``), tip at the contact
                                                  (origin = p - 0.01 f)
``grasp/net_force``            Arrows3D           sum of the contact forces, 0.01 m per N, from
                                                  the object centroid
``grasp/verdict``              TextDocument       markdown: level (OK/WARN/ERROR), reason, key values
``plots/fold``                 Scalars            commanded fold s in [0, 1]
``plots/fold/<finger>``        Scalars            each finger's fold s_i = theta_mcp / fold_to_mcp
                                                  of the drawn configuration
``plots/cable_tension``        Scalars            least total cable tension, N
``plots/normal_force/<finger>``Scalars            that finger's normal force, N (``finger_normal_forces``)
=============================  =================  ==========================================

An empty list of contacts clears ``grasp/contacts``, ``normals``, ``cones``, ``forces`` (logs
empty batches), so a released grasp does not leave stale arrows.

Sinks: ``GraspRecorder(save=path)`` writes an ``.rrd``; ``connect=url`` streams to a running
viewer or proxy (``rerun+http://127.0.0.1:9876/proxy``); ``serve=True`` starts the ``rerun``
command-line server bound to 127.0.0.1 (``rerun --serve-web --bind 127.0.0.1``: a gRPC proxy and
a web viewer at ``http://127.0.0.1:<web_port>``) and streams to it. The SDK's own
``serve_grpc``/``serve_web_viewer`` listen on 0.0.0.0 in Rerun 0.41 and are not used.
``memory=True`` keeps the data in memory (benchmarks). Call :meth:`close` to flush.

Memory of a long recording: with ``footer=True`` (default) a saved ``.rrd`` ends in Rerun's
footer, a manifest of every chunk for random access; Rerun's file sink keeps that manifest in
memory until the file is closed, so the process grows with every chunk logged (measured with
Rerun 0.41: +86 MB per 300,000 chunks, ``python -m bench.bench_rerun_memory``; rerun_node sends
a few hundred chunks per second). ``footer=False`` writes the same chunks without it (a valid
``.rrd``: the viewer and :func:`~handgrasp_ros.viz.rrd_reader.read_rrd` read it; ``rerun rrd
optimize`` adds a footer afterwards) and the sink's memory stays flat. A node that records for
hours uses ``footer=False``, and Rerun imported through :mod:`handgrasp_ros.viz.rerun_sdk`
(its allocator then returns freed memory at once).
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from handgrasp_ros.grasp.finger_wrenches import finger_normal_forces
from handgrasp_ros.hand.config import FINGER_NAMES, HandConfig, load_hand_config
from handgrasp_ros.spatial import quaternions_xyzw, rpy_to_matrix
from handgrasp_ros.viz.rerun_sdk import rr

APPLICATION_ID = "handgrasp_ros"
#: Length of a drawn contact-force arrow per newton of force, m/N.
FORCE_SCALE_M_PER_N = 0.01
#: Drawn length of a contact normal, m.
NORMAL_LENGTH_M = 0.015
#: Drawn height of a friction cone, m.
CONE_HEIGHT_M = 0.015

FINGER_COLORS = {
    "palm": (190, 190, 190, 255),
    "thumb": (230, 120, 60, 255),
    "index": (70, 150, 230, 255),
    "middle": (90, 190, 110, 255),
    "ring": (200, 90, 180, 255),
    "pinky": (220, 200, 70, 255),
}
OBJECT_COLOR = (160, 160, 175, 150)
LEVEL_COLORS = {"OK": (60, 200, 90, 255), "WARN": (240, 180, 40, 255), "ERROR": (230, 60, 60, 255)}
_LEVEL_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


class Nanos(int):
    """An exact time in integer nanoseconds (a plain int or float means seconds)."""


def time_ns(t: Any) -> int:
    """Nanoseconds of ``t``: a ROS stamp (``sec``/``nanosec``), :class:`Nanos`, or seconds."""
    if isinstance(t, Nanos):
        return int(t)
    if hasattr(t, "sec") and hasattr(t, "nanosec"):
        return int(t.sec) * 1_000_000_000 + int(t.nanosec)
    if isinstance(t, np.datetime64):
        return int(t.astype("datetime64[ns]").astype(np.int64))
    return int(round(float(t) * 1e9))


def link_mesh(config: HandConfig, link: str, sections: int = 12) -> trimesh.Trimesh:
    """The drawn mesh of a link in its own frame (m).

    Palm: a ``palm_size`` box centred at the origin. Finger link: the config's mesh file when
    given (scaled and placed by its xyz/rpy), else a capsule of the link length along +x from
    the joint with the link's collision radius.
    """
    if link == "palm":
        return trimesh.creation.box(extents=config.palm_size)
    for f in config.fingers:
        if link in f.link_names:
            k = f.link_names.index(link)
            m = f.meshes.get(link)
            if m is not None:
                mesh = trimesh.load(m.path, force="mesh")
                mesh.apply_scale(m.scale)
                T = np.eye(4)
                T[:3, :3] = rpy_to_matrix(m.rpy)
                T[:3, 3] = m.xyz
                mesh.apply_transform(T)
                return mesh
            L, r = f.link_lengths[k], f.link_radii[k]
            mesh = trimesh.creation.capsule(height=L, radius=r, count=[sections, sections])
            T = np.eye(4)
            T[:3, :3] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]  # local z -> +x
            T[0, 3] = 0.5 * L
            mesh.apply_transform(T)
            return mesh
    raise KeyError(f"unknown link {link!r}")


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_local_server(grpc_port: int = 0, web_port: int = 0, *, web: bool = True,
                       timeout: float = 15.0) -> tuple[str, str | None, subprocess.Popen]:
    """Start ``rerun --serve-web`` (or ``--serve-grpc``) bound to 127.0.0.1.

    Returns (gRPC proxy url for :meth:`GraspRecorder.connect`, web viewer url or None, process).
    Port 0 picks a free port. Raises RuntimeError when the ``rerun`` command is missing or
    does not start listening within ``timeout`` s.
    """
    exe = Path(sys.executable).parent / "rerun"
    cmd = str(exe) if exe.exists() else shutil.which("rerun")
    if not cmd:
        raise RuntimeError("the 'rerun' command (from rerun-sdk) is not on PATH")
    grpc_port = grpc_port or _free_port()
    args = [cmd, "--bind", "127.0.0.1", "--port", str(grpc_port)]
    web_url = None
    if web:
        web_port = web_port or _free_port()
        args += ["--serve-web", "--web-viewer-port", str(web_port)]
        web_url = f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc_port}%2Fproxy"
    else:
        args += ["--serve-grpc"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + timeout
    while True:
        try:
            with socket.create_connection(("127.0.0.1", grpc_port), timeout=0.2):
                break
        except OSError:
            if proc.poll() is not None:
                raise RuntimeError(f"'rerun' server exited with {proc.returncode}") from None
            if time.monotonic() > deadline:
                stop_local_server(proc)
                raise RuntimeError(f"'rerun' server did not listen on 127.0.0.1:{grpc_port} in {timeout} s") from None
            time.sleep(0.05)
    return f"rerun+http://127.0.0.1:{grpc_port}/proxy", web_url, proc


def stop_local_server(proc: subprocess.Popen, timeout: float = 5.0) -> None:
    """Stop a server of :func:`start_local_server` and every process of its session: the
    ``rerun`` command is a Python wrapper that runs the viewer binary as a child, which a
    SIGTERM to the wrapper alone left running after its node had exited."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        deadline = time.monotonic() + timeout
        try:
            os.killpg(proc.pid, sig)  # its own process group (start_new_session)
            while time.monotonic() < deadline:
                proc.poll()  # reaps the wrapper, whose zombie would keep the group alive
                os.killpg(proc.pid, 0)  # raises once no process of the group is left
                time.sleep(0.05)
        except ProcessLookupError:
            return


class GraspRecorder:
    """Logs the hand, the object and the grasp to one Rerun recording.

    Args:
        config: the hand description (default: the package's).
        save: path of an ``.rrd`` to write (its folder is created).
        connect: URL of a running Rerun gRPC proxy/viewer to stream to.
        serve: start a local ``rerun --serve-web`` bound to 127.0.0.1 and stream to it
            (``web_url`` then holds the viewer address).
        memory: keep everything in memory (for benchmarks); the default when no sink is given.
        time_kind: ``"timestamp"`` (stamps since the epoch) or ``"duration"``.
        recording_id: optional Rerun recording id.
        kinematics: a :class:`HandKinematics` to reuse (default: built from ``config``).
        batch_frames: hand frames buffered per ``send_columns`` (1: send each frame at once).
            A live caller should also call :meth:`flush_hand` on a timer (rerun_node: 10 Hz).
        footer: with ``save``, end the file with Rerun's chunk manifest (random access), which
            the sink holds in memory until :meth:`close`: memory grows with the recording's
            length (see the module docstring); False for long-running recorders.
        flush_tick_s: period of Rerun's chunk batcher, s (None: Rerun's default, 0.2 s). Fewer,
            larger chunks for a file nobody watches live: Rerun's sink still keeps ~26 B per
            chunk without a footer (``python -m bench.bench_rerun_memory``).

    Exactly one of ``save``, ``connect``, ``serve``, ``memory`` may be given.
    """

    def __init__(self, config: HandConfig | None = None, *, save: str | Path | None = None,
                 connect: str | None = None, serve: bool = False, memory: bool = False,
                 grpc_port: int = 0, web_port: int = 0, time_kind: str = "timestamp",
                 recording_id: str | None = None, kinematics=None, batch_frames: int = 25,
                 footer: bool = True, flush_tick_s: float | None = None) -> None:
        if sum(bool(x) for x in (save, connect, serve, memory)) > 1:
            raise ValueError("give at most one of save, connect, serve, memory")
        if time_kind not in ("timestamp", "duration"):
            raise ValueError(f"time_kind must be 'timestamp' or 'duration', got {time_kind!r}")
        if kinematics is None:
            from handgrasp_ros.kinematics import HandKinematics

            kinematics = HandKinematics(config if config is not None else load_hand_config())
        self.kin = kinematics
        self.config = kinematics.config
        self.time_kind = time_kind
        batcher = None if flush_tick_s is None else rr.ChunkBatcherConfig(flush_tick=float(flush_tick_s))
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id, batcher_config=batcher)
        self.save_path: Path | None = None
        self.web_url: str | None = None
        self.grpc_url: str | None = None
        self._server: subprocess.Popen | None = None
        self._memory = None
        if save:
            self.save_path = Path(save)
            self.save_path.parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(str(self.save_path), write_footer=bool(footer))
        elif connect:
            self.grpc_url = connect
            self.rec.connect_grpc(connect)
        elif serve:
            self.grpc_url, self.web_url, self._server = start_local_server(grpc_port, web_port)
            self.rec.connect_grpc(self.grpc_url)
        else:
            self._memory = self.rec.memory_recording()
        self._fingers = self.config.fingers
        self._finger_names = self.config.finger_names
        self._mcp_index = []
        i = 0
        for f in self._fingers:
            self._mcp_index.append(i)
            i += f.n_joints
        self._fold_to_mcp = np.array([f.fold_to_mcp for f in self._fingers])
        self._object_pose: np.ndarray | None = None
        self._object_centroid_palm: np.ndarray | None = None
        self._object_digest: bytes | None = None
        #: Object meshes sent (each distinct geometry once).
        self.objects_logged = 0
        self.frames = 0
        self._closed = False
        self.batch_frames = max(1, int(batch_frames))
        self._links = tuple(self.kin.link_names)
        self._hand_buf: list[tuple[int, np.ndarray, np.ndarray, np.ndarray | None]] = []
        self.rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.log_hand_meshes()
        self.rec.log("hand/fingertips", rr.Points3D.from_fields(labels=list(self._finger_names), radii=0.002),
                     static=True)

    # ------------------------------------------------------------------ time
    def set_time(self, t: Any) -> None:
        """Set the ``time`` timeline (None: keep the current time)."""
        if t is None:
            return
        ns = time_ns(t)
        if self.time_kind == "timestamp":
            self.rec.set_time("time", timestamp=np.datetime64(ns, "ns"))
        else:
            self.rec.set_time("time", duration=np.timedelta64(ns, "ns"))

    # ------------------------------------------------------------------ hand
    def log_hand_meshes(self) -> None:
        """Log every link mesh once (static, link frame)."""
        for link in self.kin.link_names:
            mesh = link_mesh(self.config, link)
            color = FINGER_COLORS.get(self.kin.finger_of_link(link), FINGER_COLORS["palm"])
            self.rec.log(
                f"hand/{link}",
                rr.Mesh3D(vertex_positions=np.asarray(mesh.vertices, dtype=np.float32),
                          triangle_indices=np.asarray(mesh.faces, dtype=np.uint32),
                          vertex_normals=np.asarray(mesh.vertex_normals, dtype=np.float32),
                          albedo_factor=color),
                static=True,
            )

    def log_hand(self, t: Any, angles: Sequence[float] | np.ndarray, *, folds: bool = True) -> np.ndarray:
        """Log the transform of every link (FK of ``angles``, suite order, rad) and the fingertips.

        With ``folds``, also ``plots/fold/<finger>`` (each finger's MCP angle / fold_to_mcp).
        Frames are buffered and sent as columns every ``batch_frames`` frames (and by
        :meth:`flush_hand`, :meth:`flush`, :meth:`close`). Returns the (5, 3) fingertips logged.
        """
        a = np.asarray(angles, dtype=float)
        if t is None:
            raise ValueError("log_hand needs a time")
        poses = self.kin.link_poses(a)
        tips = self.kin.fingertip_positions(a)
        self._hand_buf.append((time_ns(t), np.stack([poses[l] for l in self._links]), tips,
                               a[self._mcp_index] / self._fold_to_mcp if folds else None))
        self.frames += 1
        if len(self._hand_buf) >= self.batch_frames:
            self.flush_hand()
        return tips

    def _time_column(self, ns: np.ndarray):
        if self.time_kind == "timestamp":
            return rr.TimeColumn("time", timestamp=ns.astype("datetime64[ns]"))
        return rr.TimeColumn("time", duration=ns.astype("timedelta64[ns]"))

    def flush_hand(self) -> None:
        """Send the buffered hand frames (one ``send_columns`` per entity)."""
        buf, self._hand_buf = self._hand_buf, []
        if not buf:
            return
        ns = np.array([b[0] for b in buf], dtype=np.int64)
        poses = np.stack([b[1] for b in buf])  # (n, links, 4, 4)
        tips = np.stack([b[2] for b in buf])  # (n, 5, 3)
        quats = quaternions_xyzw(poses[:, :, :3, :3])  # (n, links, 4) x y z w
        index = [self._time_column(ns)]
        send = self.rec.send_columns
        for j, link in enumerate(self._links):
            send(f"hand/{link}", indexes=index,
                 columns=rr.Transform3D.columns(translation=poses[:, j, :3, 3], quaternion=quats[:, j]))
        n, k = tips.shape[:2]
        send("hand/fingertips", indexes=index,
             columns=rr.Points3D.columns(positions=tips.reshape(-1, 3)).partition([k] * n))
        fold_rows = [i for i, b in enumerate(buf) if b[3] is not None]
        if fold_rows:
            fidx = [self._time_column(ns[fold_rows])]
            folds = np.stack([buf[i][3] for i in fold_rows])
            for j, name in enumerate(self._finger_names):
                send(f"plots/fold/{name}", indexes=fidx, columns=rr.Scalars.columns(scalars=folds[:, j]))

    def log_fingertips(self, t: Any, positions: np.ndarray, entity: str = "kinematics/fingertips") -> None:
        """Log fingertip positions as received (palm frame, m), e.g. from /hand/fingertips."""
        self.set_time(t)
        p = np.asarray(positions, dtype=float).reshape(-1, 3)
        labels = list(self._finger_names) if len(p) == len(self._finger_names) else None
        self.rec.log(entity, rr.Points3D(p, labels=labels, radii=0.0015))

    def folds_from_angles(self, angles: Sequence[float] | np.ndarray) -> dict[str, float]:
        """Each finger's fold s_i = theta_mcp / fold_to_mcp."""
        a = np.asarray(angles, dtype=float)
        return {n: float(v) for n, v in zip(self._finger_names, a[self._mcp_index] / self._fold_to_mcp)}

    # ------------------------------------------------------------------ object
    def log_object(self, t: Any, obj) -> None:
        """Log a :class:`GraspObject`: its display mesh and centroid (static, object frame) and its pose.

        The mesh is sent only when the geometry differs from the last one logged (a digest of
        its vertices and faces): a stream of pose changes logs transforms only, so the
        recording does not grow by a mesh per pose."""
        mesh = obj.display_mesh
        digest = hashlib.blake2b(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes()
                                 + np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes()
                                 + np.asarray(obj.centroid, dtype=np.float64).tobytes(), digest_size=16).digest()
        if digest == self._object_digest:
            self.log_object_pose(t, obj.pose, centroid=obj.centroid)
            return
        self._object_digest = digest
        self.objects_logged += 1
        self.rec.log(
            "object",
            rr.Mesh3D(vertex_positions=np.asarray(mesh.vertices, dtype=np.float32),
                      triangle_indices=np.asarray(mesh.faces, dtype=np.uint32),
                      vertex_normals=np.asarray(mesh.vertex_normals, dtype=np.float32),
                      albedo_factor=OBJECT_COLOR),
            static=True,
        )
        self.rec.log("object/centroid", rr.Points3D([obj.centroid], radii=0.002, colors=[(20, 20, 20)]),
                     static=True)
        self._object_pose = None
        self.log_object_pose(t, obj.pose, centroid=obj.centroid)

    def log_object_pose(self, t: Any, pose: np.ndarray, centroid: np.ndarray | None = None) -> bool:
        """Log the object transform (palm <- object) if it changed; returns True when logged."""
        T = np.asarray(pose, dtype=float)
        if centroid is not None:
            self._object_centroid_palm = T[:3, :3] @ np.asarray(centroid, dtype=float) + T[:3, 3]
        if self._object_pose is not None and np.array_equal(T, self._object_pose):
            return False
        self.set_time(t)
        self.rec.log("object", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))
        self._object_pose = T.copy()
        return True

    # ------------------------------------------------------------------ grasp
    def log_contacts(self, t: Any, points: np.ndarray, normals: np.ndarray, *, labels: Sequence[str] | None = None,
                     mu: float | None = None, cone_facets: int = 8) -> None:
        """Log contact points, inward normals and (when ``mu`` is given) friction cones (palm frame)."""
        self.set_time(t)
        P = np.asarray(points, dtype=float).reshape(-1, 3)
        N = np.asarray(normals, dtype=float).reshape(-1, 3)
        colors = None
        if labels is not None:
            labels = [str(x) for x in labels]
            colors = [FINGER_COLORS.get(self.kin.finger_of_link(l), FINGER_COLORS.get(l, FINGER_COLORS["palm"]))
                      for l in labels]
        self.rec.log("grasp/contacts", rr.Points3D(P, labels=labels, colors=colors, radii=0.0015))
        self.rec.log("grasp/normals", rr.Arrows3D(origins=P - NORMAL_LENGTH_M * N, vectors=NORMAL_LENGTH_M * N,
                                                  colors=(40, 40, 230)))
        if mu is not None:
            segs = np.zeros((0, 2, 3))
            if len(P):
                from handgrasp_ros.grasp.contact_frame import contact_bases
                from handgrasp_ros.grasp.friction_cone import drawn_edge_ends

                ends = drawn_edge_ends(P, contact_bases(N), mu, cone_facets, CONE_HEIGHT_M)  # (k, m, 3)
                apex = np.broadcast_to(P[:, None, :], ends.shape)
                edges = np.stack([apex, ends], axis=2)  # (k, m, 2, 3)
                rim = np.stack([ends, np.roll(ends, -1, axis=1)], axis=2)  # (k, m, 2, 3)
                segs = np.concatenate([edges, rim], axis=1).reshape(-1, 2, 3)
            self.rec.log("grasp/cones", rr.LineStrips3D(segs, colors=(120, 120, 120), radii=0.0003))

    def log_forces(self, t: Any, points: np.ndarray, forces: np.ndarray, *, labels: Sequence[str] | None = None) -> None:
        """Log contact forces (N, applied to the object) as arrows ending at the contact points."""
        self.set_time(t)
        P = np.asarray(points, dtype=float).reshape(-1, 3)
        F = np.asarray(forces, dtype=float).reshape(-1, 3) * FORCE_SCALE_M_PER_N
        self.rec.log("grasp/forces", rr.Arrows3D(origins=P - F, vectors=F, colors=(230, 60, 60),
                                                 labels=None if labels is None else [str(x) for x in labels]))

    def log_net_force(self, t: Any, force: np.ndarray, origin: np.ndarray | None = None) -> None:
        """Log the net force on the object (N) from ``origin`` (default: the object centroid, else 0)."""
        self.set_time(t)
        o = origin if origin is not None else self._object_centroid_palm
        o = np.zeros(3) if o is None else np.asarray(o, dtype=float)
        self.rec.log("grasp/net_force", rr.Arrows3D(origins=[o], vectors=[np.asarray(force, dtype=float) * FORCE_SCALE_M_PER_N],
                                                    colors=[(240, 140, 0)]))

    def log_verdict(self, t: Any, level: str | int, message: str, values: Mapping[str, Any] | None = None) -> None:
        """Log the verdict as a markdown document (level OK/WARN/ERROR or a DiagnosticStatus byte)."""
        self.set_time(t)
        if isinstance(level, (bytes, bytearray)):
            level = level[0]
        lv = _LEVEL_NAMES.get(int(level), str(level)) if not isinstance(level, str) else level
        lines = [f"## {lv}", "", str(message)]
        if values:
            lines += ["", "| key | value |", "|---|---|"]
            lines += [f"| {k} | {v} |" for k, v in values.items()]
        self.rec.log("grasp/verdict", rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN))

    def log_grasp(self, t: Any, contacts: Sequence[Any], result=None, *, forces: np.ndarray | None = None,
                  mu: float | None = None, cone_facets: int | None = None, centroid: np.ndarray | None = None) -> None:
        """Log a grasp: contacts, normals, cones, forces, net force, verdict and normal forces.

        Args:
            contacts: :class:`Contact` objects (palm frame).
            result: a :class:`GraspResult` (forces, mu, cone facets, verdict, tension), or None.
            forces: (k, 3) contact forces, N, when no ``result`` is given.
            mu, cone_facets: friction cone (default: the result's).
            centroid: origin of the net-force arrow (default: the logged object's centroid).
        """
        self.set_time(t)
        P = np.array([c.point for c in contacts], dtype=float).reshape(-1, 3)
        N = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 3)
        links = [c.link for c in contacts]
        if result is not None:
            mu = result.mu if mu is None else mu
            cone_facets = result.cone_facets if cone_facets is None else cone_facets
            if forces is None and result.forces:
                forces = np.array([cf.force_N for cf in result.forces], dtype=float)
        self.log_contacts(None, P, N, labels=links, mu=mu, cone_facets=cone_facets or 8)
        F = np.zeros((len(P), 3)) if forces is None else np.asarray(forces, dtype=float).reshape(-1, 3)
        self.log_forces(None, P, F)
        self.log_net_force(None, F.sum(axis=0), centroid)
        normal = finger_normal_forces(contacts, F) if len(P) else {}
        if normal:
            self.log_scalars(None, normal_forces=normal)
        if result is not None:
            values = {"holds": result.holds, "force_closure": result.force_closure,
                      "contacts": len(result.contacts), "reason_code": result.reason_code.value}
            if result.epsilon is not None:
                values["epsilon"] = f"{result.epsilon:.4g}"
            if result.tension is not None:
                values["cable_tension_N"] = f"{result.tension.total_N:.4g}"
                self.log_scalars(None, cable_tension=result.tension.total_N)
            self.log_verdict(None, result.level, result.reason, values)

    # ------------------------------------------------------------------ scalars
    def log_scalars(self, t: Any, *, fold: float | None = None, folds: Mapping[str, float] | None = None,
                    cable_tension: float | None = None, normal_forces: Mapping[str, float] | None = None) -> None:
        """Log time series: ``plots/fold``, ``plots/fold/<finger>``, ``plots/cable_tension`` (N),
        ``plots/normal_force/<finger>`` (N). Non-finite values are skipped."""
        self.set_time(t)
        log = self.rec.log
        if fold is not None and math.isfinite(fold):
            log("plots/fold", rr.Scalars(float(fold)))
        for k, v in (folds or {}).items():
            if math.isfinite(v):
                log(f"plots/fold/{k}", rr.Scalars(float(v)))
        if cable_tension is not None and math.isfinite(cable_tension):
            log("plots/cable_tension", rr.Scalars(float(cable_tension)))
        for k, v in (normal_forces or {}).items():
            if math.isfinite(v):
                log(f"plots/normal_force/{k}", rr.Scalars(float(v)))

    # ------------------------------------------------------------------ life cycle
    def flush(self) -> None:
        self.flush_hand()
        self.rec.flush()

    def memory_bytes(self) -> bytes:
        """The recording so far as .rrd bytes (memory sink only)."""
        if self._memory is None:
            raise RuntimeError("not a memory recording")
        self.flush()
        return bytes(self._memory.drain_as_bytes())

    def close(self) -> None:
        """Flush and close the sink (the .rrd is complete afterwards); stops a served viewer."""
        if self._closed:
            return
        self._closed = True
        try:
            self.flush_hand()
            self.rec.flush()
            self.rec.disconnect()
        finally:
            if self._server is not None:
                stop_local_server(self._server)
                self._server = None

    def __enter__(self) -> GraspRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["APPLICATION_ID", "CONE_HEIGHT_M", "FINGER_NAMES", "FORCE_SCALE_M_PER_N", "GraspRecorder",
           "NORMAL_LENGTH_M", "Nanos", "link_mesh", "start_local_server", "time_ns"]
