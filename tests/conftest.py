"""Shared fixtures: paths, the hand, and (for integration tests) a colcon install and ROS helpers."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
YCB_ROOT = REPO / "data" / "ycb"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def ycb_root() -> Path:
    """The YCB collision meshes and masses shipped in data/ycb/ (CC BY 4.0)."""
    assert (YCB_ROOT / "YcbTennisBall" / "collision_vhacd.obj").is_file(), f"{YCB_ROOT} is incomplete"
    return YCB_ROOT


@pytest.fixture(scope="session")
def hand_config():
    from handgrasp_ros.hand.config import load_hand_config

    return load_hand_config(REPO / "config" / "raptor_hand.yaml")


@pytest.fixture(scope="session")
def kin(hand_config):
    from handgrasp_ros.kinematics import HandKinematics

    return HandKinematics(hand_config)
