"""Shared fixtures: paths, the hand, and (for integration tests) a colcon install and ROS helpers.

Each test session talks DDS in a domain of its own: before anything imports rclpy this module
picks a free ``ROS_DOMAIN_ID`` (reserved by a lock file while the session runs, so two sessions
on one machine never share one) and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``; the node
processes the tests start inherit both. ``HANDGRASP_TEST_ROS_DOMAIN_ID`` forces the domain.
"""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from pathlib import Path
from typing import IO

import pytest

#: Domain ids safe for every DDS vendor on Linux (ports below the ephemeral range).
DOMAIN_IDS = range(1, 102)


def reserve_ros_domain(avoid: set[int], rng: random.Random) -> tuple[int, IO[str] | None]:
    """A domain id not in ``avoid`` and not reserved by another test session, with its lock.

    The lock (``flock`` on a file in the temp folder) is released when the process ends.
    Returns ``(domain_id, lock_file)``; raises RuntimeError when every id is taken.
    """
    ids = [d for d in DOMAIN_IDS if d not in avoid]
    rng.shuffle(ids)
    for d in ids:
        f = open(Path(tempfile.gettempdir()) / f"handgrasp_test_ros_domain_{d}.lock", "w")  # noqa: SIM115
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        return d, f
    raise RuntimeError("every ROS domain id 1..101 is reserved by another test session")


def _isolate_dds() -> int:
    forced = os.environ.get("HANDGRASP_TEST_ROS_DOMAIN_ID")
    if forced:
        domain = int(forced)
    else:
        avoid = {0}  # the default domain: any other ROS program on the machine
        if os.environ.get("ROS_DOMAIN_ID", "").isdigit():
            avoid.add(int(os.environ["ROS_DOMAIN_ID"]))  # the user's own nodes
        domain, lock = reserve_ros_domain(avoid, random.Random())
        _DOMAIN_LOCKS.append(lock)
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    os.environ.pop("ROS_LOCALHOST_ONLY", None)  # deprecated; would override the range
    return domain


_DOMAIN_LOCKS: list[IO[str] | None] = []
ROS_DOMAIN = _isolate_dds()


def pytest_report_header(config) -> str:
    return f"ROS_DOMAIN_ID={ROS_DOMAIN} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (this session's own)"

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
