"""package.xml declares what the code imports; the shipped data and licences are where they are said to be."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ROS_PACKAGE = re.compile(r"^\s*(?:from|import)\s+([a-z_]+_(?:msgs|interfaces)|rclpy|ament_index_python)\b", re.M)


def _depends(kind: str) -> set[str]:
    root = ET.parse(REPO / "package.xml").getroot()
    return {e.text.strip() for e in root.iter(kind)}


def test_package_xml_declares_every_ros_package_the_code_imports():
    imported = set()
    for f in (REPO / "handgrasp_ros").rglob("*.py"):
        imported |= set(ROS_PACKAGE.findall(f.read_text()))
    assert {"rclpy", "sensor_msgs", "rcl_interfaces", "builtin_interfaces"} <= imported  # the scan works
    assert imported - _depends("exec_depend") == set()


def test_package_xml_rosdep_keys_and_licences():
    assert {"python3-numpy", "python3-scipy", "python3-yaml", "python3-lxml"} <= _depends("exec_depend")
    assert {"python3-pytest", "python3-pytest-timeout"} <= _depends("test_depend")  # pytest.ini sets a timeout
    assert "ros2launch" in _depends("exec_depend")  # the package ships a launch file
    root = ET.parse(REPO / "package.xml").getroot()
    licences = {e.text.strip(): e.get("file") for e in root.iter("license")}
    assert licences == {"Apache-2.0": "LICENSE", "CC-BY-4.0": "data/ycb/LICENSE"}
    for f in licences.values():
        assert (REPO / f).is_file()
    assert "Apache License" in (REPO / "LICENSE").read_text()[:200]


def test_every_shipped_ycb_object_has_its_collision_mesh_and_mass_and_no_visual_mesh():
    folders = sorted(p for p in (REPO / "data" / "ycb").iterdir() if p.is_dir())
    assert len(folders) == 16
    for d in folders:
        assert sorted(p.name for p in d.iterdir()) == ["collision_vhacd.obj", "model.urdf"], d
    text = (REPO / "data" / "ycb" / "LICENSE").read_text()
    assert "CC BY 4.0" in text and "Calli" in text


def test_requirements_ros_leaves_the_ros_wheels_to_the_system():
    """The Jazzy recipe's pip file: no rclpy / message wheels, no test rerun plugin; ruff is pinned for CI."""
    ros = (REPO / "requirements-ros.txt").read_text()
    pins = [ln.split("==")[0] for ln in ros.splitlines() if ln.strip() and not ln.startswith("#")]
    assert pins and not any(p.startswith("ros-") or p.startswith("rclpy") for p in pins)
    full = (REPO / "requirements.txt").read_text()
    assert re.search(r"^ruff==\d", full, re.M) and "rerunfailures" not in full


def test_no_test_is_ever_rerun(request):
    """colcon-core pulls pytest-rerunfailures in; pytest.ini switches it off for every session."""
    assert not request.config.pluginmanager.hasplugin("rerunfailures")
    assert not request.config.pluginmanager.hasplugin("pytest_rerunfailures")
