"""The test session's own DDS domain (tests/conftest.py): chosen before rclpy loads, reserved, inherited."""

from __future__ import annotations

import os
import random
import subprocess
import sys

import pytest

from tests.conftest import DOMAIN_IDS, ROS_DOMAIN, reserve_ros_domain


def test_session_domain_is_set_for_every_process_it_starts():
    assert os.environ["ROS_DOMAIN_ID"] == str(ROS_DOMAIN)
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert ROS_DOMAIN in DOMAIN_IDS
    child = subprocess.run([sys.executable, "-c", "import os; print(os.environ['ROS_DOMAIN_ID'], "
                            "os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'])"], capture_output=True, text=True)
    assert child.stdout.split() == [str(ROS_DOMAIN), "LOCALHOST"]


def _unreserved(n: int) -> list[int]:
    """``n`` ids that no session holds now (each parallel test worker holds one)."""
    free = []
    for d in DOMAIN_IDS:
        if d == ROS_DOMAIN:
            continue
        try:
            _, lock = reserve_ros_domain(set(DOMAIN_IDS) - {d}, random.Random(0))
        except RuntimeError:
            continue  # held by another session
        lock.close()
        free.append(d)
        if len(free) == n:
            return free
    raise AssertionError(f"fewer than {n} free domain ids")


def test_a_reserved_domain_is_never_handed_out_twice():
    """Two sessions: the second gets the one id left, then none is left."""
    free = _unreserved(2)
    avoid = set(DOMAIN_IDS) - set(free)
    d1, lock1 = reserve_ros_domain(avoid, random.Random(0))
    try:
        assert d1 in free
        d2, lock2 = reserve_ros_domain(avoid, random.Random(0))
        try:
            assert {d1, d2} == set(free)
            with pytest.raises(RuntimeError, match="every ROS domain id"):
                reserve_ros_domain(avoid, random.Random(0))
        finally:
            lock2.close()
        d3, lock3 = reserve_ros_domain(avoid, random.Random(0))  # released: free again
        assert d3 == d2
        lock3.close()
    finally:
        lock1.close()


def test_the_reservation_holds_against_another_process():
    free = _unreserved(1)
    d, lock = reserve_ros_domain(set(DOMAIN_IDS) - set(free), random.Random(1))
    try:
        probe = (f"import fcntl; f = open({lock.name!r}, 'w')\n"
                 "try:\n    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB); print('free')\n"
                 "except OSError:\n    print('taken')")
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True).stdout.strip()
        assert out == "taken"
    finally:
        lock.close()
