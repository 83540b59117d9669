"""The dynamic check (handgrasp_ros.simulation) against the suite's own model and verdicts."""

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest
import trimesh

from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
from handgrasp_ros.exceptions import SimulationError
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.spec import load_object, parse_object_string, pose_from_position_rpy
from handgrasp_ros.simulation import SimOptions, build_model, simulate_grasp
from handgrasp_ros.simulation.grasp_check import simulate_evaluation

THUMB_UP = (0.0, -1.0, 0.0)


@pytest.fixture(scope="module")
def kin():
    return HandKinematics()


def _cup():
    spec = parse_object_string("cylinder:radius=0.035,length=0.1")
    spec["mass"] = 0.2
    return load_object(spec).with_pose(pose_from_position_rpy((0.045, 0.0, -0.06), (1.5708, 0.0, 0.0)))


def _set_angles(sim, d, kin, angles):
    for name, a in zip(kin.joint_names, angles):
        d.qpos[sim.model.jnt_qposadr[mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT, name)]] = a


def test_the_simulated_hand_is_the_suites_hand(kin):
    sim = build_model(kin, _cup())
    d = mujoco.MjData(sim.model)
    rng = np.random.default_rng(3)
    for _ in range(5):
        angles = kin.angles_from_folds(rng.uniform(0.0, 1.0, 5).tolist())
        _set_angles(sim, d, kin, angles)
        mujoco.mj_forward(sim.model, d)
        for link, T in kin.link_poses(angles).items():
            bid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, link)
            np.testing.assert_allclose(d.xpos[bid], T[:3, 3], atol=1e-12)
            np.testing.assert_allclose(d.xmat[bid].reshape(3, 3), T[:3, :3], atol=1e-12)
    # each finger's cable: along the cam, dx = (dx/ds) ds (the suite's virtual work T dx/ds)
    for f in kin.config.fingers:
        tid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_TENDON, f"{f.name}_cable")
        lengths = []
        for s in (0.2, 0.7):
            _set_angles(sim, d, kin, kin.angles_from_folds({g.name: s for g in kin.config.fingers}))
            mujoco.mj_forward(sim.model, d)
            lengths.append(float(d.ten_length[tid]))
        assert (lengths[1] - lengths[0]) / 0.5 == pytest.approx(f.cable_excursion, rel=1e-12)
    # every geom carries the suite's mu (MuJoCo takes the larger of a pair's frictions: its
    # default of 1 on the hand would double the friction the suite judges with)
    np.testing.assert_array_equal(sim.model.geom_friction[:, 0], 0.5)
    assert (build_model(kin, _cup(), SimOptions(mu=0.3)).model.geom_friction[:, 0] == 0.3).all()
    # link masses and the object's mass are the URDF's and the object's
    assert sim.model.body_mass[sim.object_body] == pytest.approx(0.2)


def test_the_readme_cup_holds_at_its_reported_pull_and_drops_unpulled(kin):
    ev = evaluate_grasp(kin, _cup(), GraspSettings(gravity_direction=THUMB_UP, stability="weak"))
    assert ev.result.holds
    pull, held = simulate_evaluation(kin, ev)  # the weak verdict's own tensions, whatever the transmission
    assert pull == pytest.approx(ev.result.tension.total_N)
    assert held.tensions_N == pytest.approx({f: ev.result.tension.tensions_N.get(f, 0.0) for f in held.tensions_N})
    assert held.held and held.displacement_m < 0.01
    assert {c.link for c in held.contacts} >= {"thumb_distal", "index_distal"}
    _, dropped = simulate_evaluation(kin, ev, pull_N=0.0, transmission="independent")
    assert not dropped.held and dropped.displacement_m > 0.05  # it falls out of the hand


def test_an_object_out_of_reach_falls_freely(kin):
    ball = load_object(parse_object_string("sphere:radius=0.02")).with_pose(pose_from_position_rpy((0.3, 0, 0), (0, 0, 0)))
    res = simulate_grasp(kin, ball, {}, SimOptions(gravity_direction=THUMB_UP))
    # free fall for hold_s = 2 s: g t^2 / 2 = 19.6 m
    assert not res.held and res.displacement_m == pytest.approx(0.5 * 9.81 * 2.0**2, rel=0.01)
    assert res.contacts == ()


def test_bad_tensions_and_options_are_one_clear_error(kin):
    with pytest.raises(SimulationError, match="thumb must be finite and >= 0"):
        simulate_grasp(kin, _cup(), {"thumb": -1.0})
    with pytest.raises(SimulationError, match="unknown finger 'toe'"):
        simulate_grasp(kin, _cup(), {"toe": 1.0})
    with pytest.raises(SimulationError, match="condim"):
        build_model(kin, _cup(), SimOptions(condim=2))


def test_the_cli_simulates_records_and_rejects_bad_input(tmp_path, repo):
    rrd = tmp_path / "cup.rrd"
    cmd = [sys.executable, "-m", "handgrasp_ros.cli.main", "simulate", "cylinder:radius=0.035,length=0.1",
           "--mass", "0.2", "--position", "0.045", "0", "-0.06", "--rpy", "1.5708", "0", "0",
           "--gravity", "0", "-1", "0", "--stability", "weak", "--transmission", "independent", "--json", "--record", str(rrd)]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=repo, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["held"] is True and d["verdict"] == "ok" and d["pull_N"] > 0
    assert rrd.stat().st_size > 10_000
    bad = subprocess.run(cmd[:5] + ["--pull", "nan"], capture_output=True, text=True, cwd=repo, timeout=120)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "--pull" in bad.stderr


def _l_prism() -> trimesh.Trimesh:
    """An L-shaped prism (two 0.04 x 0.02 x 0.02 m arms and their 0.02 m corner), one watertight mesh."""
    P = [(0, 0), (0.06, 0), (0.06, 0.02), (0.02, 0.02), (0.02, 0.06), (0, 0.06)]
    v = [(x, y, 0.0) for x, y in P] + [(x, y, 0.02) for x, y in P]
    n = len(P)
    f = [t for i in range(n) for t in ((i, (i + 1) % n, n + (i + 1) % n), (i, n + (i + 1) % n, n + i))]
    f += [(0, 2, 1), (0, 3, 2), (0, 4, 3), (0, 5, 4), (n, n + 1, n + 2), (n, n + 2, n + 3), (n, n + 3, n + 4), (n, n + 4, n + 5)]
    m = trimesh.Trimesh(v, f, process=True)
    m.fix_normals()
    return m


def test_a_non_convex_mesh_is_simulated_as_convex_pieces_of_its_volume(kin):
    from handgrasp_ros.objects.body import GraspObject
    from handgrasp_ros.simulation.mjcf import convex_parts

    L = _l_prism()
    assert L.is_watertight and L.volume == pytest.approx(4.0e-5) and L.convex_hull.volume == pytest.approx(5.6e-5)
    pieces = convex_parts(L)
    assert len(pieces) >= 2
    volumes = [trimesh.convex.convex_hull(p).volume for p in pieces]
    # the pieces cover the L, not its hull (CoACD's pieces overlap a little at their seams)
    assert sum(volumes) == pytest.approx(L.volume, rel=0.1)
    obj = GraspObject.from_parts("l_prism", [L], mass=0.05).with_pose(pose_from_position_rpy((0.5, 0.0, 0.0), (0.0, 0.0, 0.0)))
    sim = build_model(kin, obj)
    assert sum(1 for g in range(sim.model.ngeom) if g in sim.object_geoms) == len(pieces)
    assert any("CoACD" in n for n in sim.notes)
    # a convex part stays one hull, with no note
    box = load_object(parse_object_string("box:size=0.05x0.03x0.02"))
    assert len(convex_parts(box.collision_parts[0])) == 1
