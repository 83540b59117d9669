"""The generated URDF: reproducible, loadable by Pinocchio (with and without mimic), urdfdom and yourdfpy."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from handgrasp_ros.hand.urdf import generate_urdf
from handgrasp_ros.hand.urdf import main as urdf_main

URDF_PATH = Path(__file__).resolve().parents[1] / "urdf" / "raptor_hand.urdf"


def test_committed_urdf_equals_fresh_generation(hand_config):
    assert URDF_PATH.read_bytes() == generate_urdf(hand_config).encode()


def test_cli_writes_the_same_bytes(tmp_path, repo):
    out = tmp_path / "hand.urdf"
    assert urdf_main([str(repo / "config" / "raptor_hand.yaml"), "-o", str(out)]) == 0
    assert out.read_bytes() == URDF_PATH.read_bytes()


def test_cli_bad_config_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("palm: {size: [1, 1, 1], mass: 1}\n")
    proc = subprocess.run([sys.executable, "-m", "handgrasp_ros.hand.urdf", str(bad)], capture_output=True, text=True)
    assert proc.returncode != 0
    assert proc.stderr.strip().count("\n") == 0 and "missing field 'cable'" in proc.stderr


def test_pinocchio_without_mimic_has_14_dof():
    model = pin.buildModelFromUrdf(str(URDF_PATH))
    assert model.nq == 14 and model.nv == 14
    for f in ("thumb", "index", "middle", "ring", "pinky"):
        assert model.existFrame(f"{f}_tip")


def test_pinocchio_with_mimic_has_5_dof():
    model = pin.buildModelFromUrdf(str(URDF_PATH), mimic=True)
    assert model.nv == 5


def test_mimic_is_always_of_the_mcp(hand_config):
    import xml.etree.ElementTree as ET

    root = ET.fromstring(URDF_PATH.read_text())
    mimics = {j.get("name"): j.find("mimic") for j in root.iter("joint") if j.find("mimic") is not None}
    assert len(mimics) == 9
    for name, m in mimics.items():
        finger = name.split("_")[0]
        assert m.get("joint") == f"{finger}_mcp"
    assert float(mimics["index_dip"].get("multiplier")) == pytest.approx(0.75 * 0.70)


def test_check_urdf_passes():
    exe = Path(sys.executable).parent / "check_urdf"
    if not exe.exists():
        exe = shutil.which("check_urdf")
    assert exe, "check_urdf (cmeel-urdfdom) is not installed"
    proc = subprocess.run([str(exe), str(URDF_PATH)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "Successfully Parsed XML" in proc.stdout and "root Link: palm" in proc.stdout


def _random_angles(hand_config, rng):
    lows = np.array([l for f in hand_config.fingers for l, _ in f.joint_limits])
    highs = np.array([h for f in hand_config.fingers for _, h in f.joint_limits])
    return rng.uniform(lows, highs)


@pytest.fixture(scope="module")
def yourdf():
    import yourdfpy

    return yourdfpy.URDF.load(str(URDF_PATH), build_scene_graph=True, load_meshes=False, build_collision_scene_graph=False)


def test_second_parser_fk_agrees_on_coupled_folds(kin, hand_config, yourdf):
    """yourdfpy's own FK, with its own reading of the <mimic> couplings, on random folds."""
    rng = np.random.default_rng(0)
    for _ in range(100):
        folds = rng.uniform(0, 1, size=5)
        q = kin.angles_from_folds(folds)
        yourdf.update_cfg({n: v for n, v in zip(hand_config.joint_names, q) if n.endswith("_mcp")})
        theirs = np.array([yourdf.get_transform(f.tip_frame, "palm")[:3, 3] for f in hand_config.fingers])
        np.testing.assert_allclose(kin.fingertip_positions(q), theirs, atol=1e-9)


def test_second_parser_chain_agrees_on_independent_joints(kin, hand_config, yourdf):
    """Random values for all 14 joints: compose yourdfpy's parsed origins and axes by hand."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        q = _random_angles(hand_config, rng)
        cfg = dict(zip(hand_config.joint_names, q))
        theirs = np.array([_chain(yourdf, f, cfg)[:3, 3] for f in hand_config.fingers])
        np.testing.assert_allclose(kin.fingertip_positions(q), theirs, atol=1e-9)


def _chain(robot, finger, cfg):
    T = np.eye(4)
    for jname in list(finger.joint_names) + [f"{finger.tip_frame}_joint"]:
        j = robot.joint_map[jname]
        T = T @ j.origin
        if j.type == "revolute":
            T = T @ _axis_rotation(j.axis, cfg[jname])
    return T


def _axis_rotation(axis, angle):
    """Rodrigues: R = I + sin(a) K + (1 - cos(a)) K^2."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
    return T
