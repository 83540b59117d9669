"""Shared fixtures: paths, the hand, and (for integration tests) a colcon install and ROS helpers."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """../shared/data (real meshes); tests using it skip when it is absent (a user's clone)."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"test data folder {SHARED_DATA} is absent")
    return SHARED_DATA


@pytest.fixture(scope="session")
def hand_config():
    from handgrasp_ros.hand.config import load_hand_config

    return load_hand_config(REPO / "config" / "raptor_hand.yaml")


@pytest.fixture(scope="session")
def kin(hand_config):
    from handgrasp_ros.kinematics import HandKinematics

    return HandKinematics(hand_config)
