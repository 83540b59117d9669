"""Integration fixtures: build the package with colcon once, run node executables as separate processes."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.integration.ros_harness import Listener, NodeProcess, colcon_build, install_env

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def colcon_install(tmp_path_factory) -> Path:
    """``colcon build`` of this package into a temporary workspace; returns the install prefix."""
    ws = tmp_path_factory.mktemp("colcon_ws")
    try:
        install = colcon_build(REPO, ws)
    except RuntimeError as e:
        pytest.fail(str(e))
    yield install
    shutil.rmtree(ws, ignore_errors=True)


@pytest.fixture(scope="session")
def ros_env(colcon_install) -> dict[str, str]:
    return install_env(colcon_install)


@pytest.fixture(scope="session")
def listener():
    """One rclpy context and a listener node spinning in a background thread for the whole session."""
    lst = Listener()
    yield lst
    lst.close()


@pytest.fixture
def start_node(colcon_install, ros_env):
    """Start installed node executables (as ``ros2 run`` would); stops them all after the test."""
    procs: list[NodeProcess] = []

    def _start(name: str, *ros_args: str, params_file: Path | None = None, wait: bool = True) -> NodeProcess:
        """``wait``: return once the node is set up (see NodeProcess.wait_started)."""
        p = NodeProcess.start(colcon_install, name, ros_env, ros_args, params_file=params_file)
        procs.append(p)
        return p.wait_started() if wait else p

    yield _start
    for p in procs:
        p.stop()


@pytest.fixture(autouse=True)
def _fresh_listener_messages(request):
    """Each test starts with no recorded messages (nodes of earlier tests are stopped by then)."""
    if "listener" in request.fixturenames:
        lst = request.getfixturevalue("listener")
        lst.clear()
        lst.drop_publishers()  # fresh publishers match only the nodes of this test
    yield
