"""Rerun logging core: log frames, save an .rrd, read it back through the catalog, compare."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
pytest.importorskip("datafusion")

from handgrasp_ros.contacts.contact import Contact  # noqa: E402
from handgrasp_ros.objects import cylinder, pose_from_position_rpy  # noqa: E402
from handgrasp_ros.viz import FORCE_SCALE_M_PER_N, GraspRecorder, Nanos, entity_paths, link_mesh, read_rrd, rows  # noqa: E402
from handgrasp_ros.viz.rerun_log import NORMAL_LENGTH_M, time_ns  # noqa: E402
from handgrasp_ros.viz.rerun_sdk import PURGE_DELAY_MS  # noqa: E402
from handgrasp_ros.viz.rrd_reader import text_rows  # noqa: E402

T0_NS = 1_700_000_000_123_456_789  # a ROS-like epoch stamp, exact in ns
DT_NS = 10_000_000
FOLDS = [0.0, 0.2, 0.45, 0.7, 1.0]


class _Stamp:
    def __init__(self, ns: int) -> None:
        self.sec, self.nanosec = divmod(ns, 1_000_000_000)


def _contacts():
    return [
        Contact(point=np.array([0.10, 0.0, -0.03]), normal=np.array([0.0, 0.0, 1.0]), finger="index", link="index_distal"),
        Contact(point=np.array([0.07, 0.03, -0.07]), normal=np.array([0.6, 0.0, 0.8]), finger="thumb", link="thumb_distal"),
        Contact(point=np.array([0.09, -0.02, -0.03]), normal=np.array([0.0, 0.6, 0.8]), finger="ring", link="ring_middle"),
    ]


@pytest.fixture(scope="module")
def recording(tmp_path_factory, kin):
    path = tmp_path_factory.mktemp("rrd") / "grasp.rrd"
    obj = cylinder(0.03, 0.1, mass=0.2, pose=pose_from_position_rpy((0.09, 0.0, -0.06), (0.0, 1.5707963, 0.0)))
    forces = np.array([[0.0, 0.0, 1.5], [0.9, 0.0, 1.2], [0.1, 0.4, 0.5]])
    logged = {"tips": {}, "folds": {}}
    with GraspRecorder(kin.config, save=path, kinematics=kin) as rec:
        rec.log_object(_Stamp(T0_NS), obj)
        for i, s in enumerate(FOLDS):
            t = _Stamp(T0_NS + i * DT_NS)
            a = kin.angles_from_folds(s)
            logged["tips"][time_ns(t)] = rec.log_hand(t, a)
            rec.log_scalars(t, fold=s, cable_tension=10.0 * s)
            logged["folds"][time_ns(t)] = s
        t_grasp = Nanos(T0_NS + len(FOLDS) * DT_NS)
        rec.log_grasp(t_grasp, _contacts(), forces=forces, mu=0.5, cone_facets=8, centroid=obj.centroid_palm)
        rec.log_verdict(t_grasp, 0, "holds; force closure", {"contacts": 3})
        rec.log_object_pose(t_grasp, obj.pose)  # unchanged: not logged again
        rec.log_grasp(Nanos(int(t_grasp) + DT_NS), [], forces=None)  # released: cleared
    return path, read_rrd(path), logged, obj, forces, int(t_grasp)


def test_entity_paths(recording, kin):
    _, df, *_ = recording
    paths = entity_paths(df)
    expected = {f"hand/{l}" for l in kin.link_names} | {
        "hand/fingertips", "object", "object/centroid", "grasp/contacts", "grasp/normals", "grasp/cones",
        "grasp/forces", "grasp/net_force", "grasp/verdict", "plots/fold", "plots/cable_tension",
    } | {f"plots/fold/{f}" for f in kin.config.finger_names} | {
        f"plots/normal_force/{f}" for f in ("index", "thumb", "ring")}
    assert expected <= paths, expected - paths


def test_fingertips_equal_fk_at_logged_times(recording, kin):
    _, df, logged, *_ = recording
    got = dict(rows(df, "hand/fingertips", "Points3D", "positions"))
    assert sorted(got) == sorted(logged["tips"])
    for i, s in enumerate(FOLDS):
        t = T0_NS + i * DT_NS
        expected = kin.fingertip_positions(kin.angles_from_folds(s))
        np.testing.assert_allclose(got[t], expected, atol=1e-6)


def test_link_transforms_and_meshes(recording, kin):
    _, df, *_ = recording
    s = FOLDS[3]
    t = T0_NS + 3 * DT_NS
    poses = kin.link_poses(kin.angles_from_folds(s))
    for link in ("index_distal", "thumb_proximal", "palm"):
        tr = dict(rows(df, f"hand/{link}", "Transform3D", "translation"))[t]
        x, y, z, w = dict(rows(df, f"hand/{link}", "Transform3D", "quaternion"))[t].reshape(4)
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(tr.reshape(3), poses[link][:3, 3], atol=1e-6)
        np.testing.assert_allclose(R, poses[link][:3, :3], atol=1e-6)
    # The distal link's mesh reaches the fingertip: its far end is at local x = L + r.
    verts = rows(df, "hand/index_distal", "Mesh3D", "vertex_positions")[0][1]
    f = kin.config.finger("index")
    assert verts[:, 0].max() == pytest.approx(f.link_lengths[2] + f.link_radii[2], abs=1e-4)
    assert verts[:, 0].min() == pytest.approx(-f.link_radii[2], abs=1e-4)
    np.testing.assert_allclose(verts, np.asarray(link_mesh(kin.config, "index_distal").vertices), atol=1e-7)
    palm = rows(df, "hand/palm", "Mesh3D", "vertex_positions")[0][1]
    np.testing.assert_allclose(palm.max(axis=0) - palm.min(axis=0), kin.config.palm_size, atol=1e-7)


def test_contacts_forces_and_verdict(recording):
    _, df, _, obj, forces, t_grasp = recording
    cs = _contacts()
    P = np.array([c.point for c in cs])
    N = np.array([c.normal for c in cs])
    got = dict(rows(df, "grasp/contacts", "Points3D", "positions"))
    np.testing.assert_allclose(got[t_grasp], P, atol=1e-6)
    assert len(got[t_grasp + DT_NS]) == 0  # released: cleared
    vec = dict(rows(df, "grasp/forces", "Arrows3D", "vectors"))
    org = dict(rows(df, "grasp/forces", "Arrows3D", "origins"))
    np.testing.assert_allclose(vec[t_grasp], FORCE_SCALE_M_PER_N * forces, atol=1e-6)
    np.testing.assert_allclose(org[t_grasp] + vec[t_grasp], P, atol=1e-6)  # arrow tips at the contacts
    nvec = dict(rows(df, "grasp/normals", "Arrows3D", "vectors"))[t_grasp]
    np.testing.assert_allclose(nvec, NORMAL_LENGTH_M * N, atol=1e-6)
    net = dict(rows(df, "grasp/net_force", "Arrows3D", "vectors"))[t_grasp]
    np.testing.assert_allclose(net.reshape(3), FORCE_SCALE_M_PER_N * forces.sum(axis=0), atol=1e-6)
    net_o = dict(rows(df, "grasp/net_force", "Arrows3D", "origins"))[t_grasp]
    np.testing.assert_allclose(net_o.reshape(3), obj.centroid_palm, atol=1e-6)
    # Cones: per contact 8 edges then 8 rim segments; edges start at the contact point, open outward
    # at the friction angle (the pyramid's edges lie on the cone of coefficient mu = 0.5).
    strips = df.loc[df["time"].astype("int64") == t_grasp, "/grasp/cones:LineStrips3D:strips"].dropna().iloc[0]
    segs = np.array([np.array(list(s_), dtype=float) for s_ in strips])
    assert segs.shape == (3 * 16, 2, 3)
    for i in range(3):
        edges = segs[16 * i: 16 * i + 8]
        np.testing.assert_allclose(edges[:, 0], np.broadcast_to(P[i], (8, 3)), atol=1e-6)
        d = edges[:, 1] - edges[:, 0]
        cosang = -(d @ N[i]) / np.linalg.norm(d, axis=1)
        np.testing.assert_allclose(cosang, 1 / np.sqrt(1 + 0.5**2), atol=1e-5)
    normal = dict(rows(df, "plots/normal_force/thumb", "Scalars", "scalars"))[t_grasp]
    assert normal[0] == pytest.approx(float(forces[1] @ N[1]))
    (t, text), *_ = text_rows(df, "grasp/verdict")
    assert t == t_grasp and "OK" in text and "force closure" in text


def test_scalars_and_object(recording, kin):
    _, df, logged, obj, *_ = recording
    fold = dict(rows(df, "plots/fold", "Scalars", "scalars"))
    assert {t: v[0] for t, v in fold.items()} == pytest.approx(logged["folds"])
    thumb = dict(rows(df, "plots/fold/thumb", "Scalars", "scalars"))
    for t, s in logged["folds"].items():
        assert thumb[t][0] == pytest.approx(s, abs=1e-9)
    tr = rows(df, "object", "Transform3D", "translation")
    assert len(tr) == 1  # logged once: the unchanged pose was skipped
    np.testing.assert_allclose(tr[0][1].reshape(3), obj.pose[:3, 3], atol=1e-6)
    verts = rows(df, "object", "Mesh3D", "vertex_positions")[0][1]
    np.testing.assert_allclose(verts, np.asarray(obj.display_mesh.vertices), atol=1e-6)


def test_quaternions_and_batching(kin, tmp_path):
    from handgrasp_ros.spatial import quaternions_xyzw

    rng = np.random.default_rng(0)
    A = rng.normal(size=(200, 3, 3))
    Q, _ = np.linalg.qr(A)
    Q *= np.sign(np.linalg.det(Q))[:, None, None]
    Q = np.concatenate([Q, np.diag([1.0, -1, -1])[None], np.diag([-1.0, 1, -1])[None], np.diag([-1.0, -1, 1])[None]])
    x, y, z, w = quaternions_xyzw(Q).T
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                  np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                  np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)
    np.testing.assert_allclose(R, Q, atol=1e-12)
    # Frames are buffered: batch sizes 1 and 3 both record every frame, in order.
    for b in (1, 3):
        path = tmp_path / f"b{b}.rrd"
        with GraspRecorder(kin.config, save=path, kinematics=kin, batch_frames=b) as rec:
            for i in range(7):
                rec.log_hand(Nanos(1_000 + i), kin.angles_from_folds(i / 6))
        got = rows(read_rrd(path), "hand/fingertips", "Points3D", "positions")
        assert [t for t, _ in got] == [1_000 + i for i in range(7)]
        np.testing.assert_allclose(got[-1][1], kin.fingertip_positions(kin.angles_from_folds(1.0)), atol=1e-6)


def test_memory_sink_and_time_helpers():
    assert time_ns(1.5) == 1_500_000_000
    assert time_ns(Nanos(7)) == 7
    assert time_ns(_Stamp(T0_NS)) == T0_NS
    with pytest.raises(ValueError):
        GraspRecorder(save="x.rrd", memory=True)


def test_footer_is_optional_and_a_file_without_it_reads_back(tmp_path, kin):
    """footer=False (rerun_node's default: Rerun's file sink holds the footer's chunk manifest in
    memory until the file closes) writes no footer; the file is still a complete recording."""
    a = kin.angles_from_folds(0.5)
    for footer in (True, False):
        path = tmp_path / f"footer_{footer}.rrd"
        with GraspRecorder(kin.config, save=path, kinematics=kin, footer=footer) as rec:
            for i in range(3):
                rec.log_hand(Nanos(T0_NS + i * DT_NS), a)
        assert (b"RRF2FOOT" in path.read_bytes()[-64:]) is footer
        tips = dict(rows(read_rrd(path), "hand/fingertips", "Points3D", "positions"))
        assert sorted(tips) == [T0_NS + i * DT_NS for i in range(3)]
        np.testing.assert_allclose(tips[T0_NS], kin.fingertip_positions(a), atol=1e-6)


def _rerun_purge_delay(repo, module: str, **env: str) -> str:
    """The ``purge_delay`` Rerun's mimalloc reports when it loads (MIMALLOC_VERBOSE), in a fresh
    process whose first import is ``module``."""
    clean = {k: v for k, v in os.environ.items() if not k.startswith("MIMALLOC_")}
    out = subprocess.run([sys.executable, "-c", f"import {module}"], cwd=repo, capture_output=True, text=True,
                         timeout=120, env={**clean, "MIMALLOC_VERBOSE": "1", **env})
    assert out.returncode == 0, out.stderr[-2000:]
    m = re.search(r"^mimalloc: option 'purge_delay': (\S+)", out.stderr, re.M)  # Rerun's (pyarrow's has no prefix)
    assert m, out.stderr[-2000:]
    return m.group(1)


def test_rerun_node_loads_rerun_returning_freed_memory_at_once(repo):
    # Rerun's default keeps freed pages 1 s, which a steady stream of chunks turns into growth (issue 20)
    assert _rerun_purge_delay(repo, "rerun") == "1000"
    assert _rerun_purge_delay(repo, "handgrasp_ros.nodes.rerun_node") == PURGE_DELAY_MS == "0"
    assert _rerun_purge_delay(repo, "handgrasp_ros.viz") == "0"


def test_a_purge_delay_in_the_environment_wins(repo):
    assert _rerun_purge_delay(repo, "handgrasp_ros.viz.rerun_log", MIMALLOC_PURGE_DELAY="250") == "250"


def _process_group(pgid: int) -> list[int]:
    """PIDs of the live processes whose process group is ``pgid`` (from /proc)."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                fields = Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                out.append(int(d))
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process groups from /proc")
def test_closing_a_served_recorder_stops_the_whole_viewer():
    """The ``rerun`` command runs the viewer binary as a child: closing the recorder stops both
    (a SIGTERM to the command alone left the viewer running, one per rerun_node run)."""
    rec = GraspRecorder(serve=True, grpc_port=0, web_port=0)
    pgid = rec._server.pid
    assert len(_process_group(pgid)) >= 2  # the command and the viewer it started
    rec.close()
    assert _process_group(pgid) == []
