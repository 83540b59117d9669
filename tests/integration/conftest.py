"""Integration fixtures: build the package with colcon once, run node executables as separate processes."""

from __future__ import annotations

import fcntl
import shutil
from pathlib import Path

import pytest

from tests.integration.ros_harness import Listener, NodeProcess, colcon_build, install_env

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def colcon_install(tmp_path_factory, request) -> Path:
    """``colcon build`` of this package into a temporary workspace; returns the install prefix.

    Under pytest-xdist the workers of one run share one build: the first to get here builds
    (the others wait on a lock), so two builds never write beside each other."""
    worker = getattr(request.config, "workerinput", None)
    if worker is None:
        ws, lock_path = tmp_path_factory.mktemp("colcon_ws"), None
    else:  # the run's workers share the parent of their temporary folders
        ws = tmp_path_factory.getbasetemp().parent / f"colcon_ws_{worker['testrunuid']}"
        lock_path = ws.with_suffix(".lock")
        ws.mkdir(exist_ok=True)
    with open(lock_path or ws / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = ws / "install" / ".built"
        if not done.exists():
            try:
                colcon_build(REPO, ws)
            except RuntimeError as e:
                pytest.fail(str(e))
            done.touch()
    yield ws / "install"
    if worker is None:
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
    for p in procs:  # SIGINT to all first: they shut down side by side, not one after another
        p.interrupt()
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
