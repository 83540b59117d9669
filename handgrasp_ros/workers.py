"""How worker processes start: the one rule for :mod:`handgrasp_ros.batch` and the design study's
local engine (:mod:`handgrasp_ros.study.run`)."""

from __future__ import annotations

import multiprocessing as mp
import threading
from multiprocessing.context import BaseContext


def process_context() -> BaseContext:
    """The ``multiprocessing`` context of a pool started now.

    ``fork`` when this process has one thread: the workers inherit its imports and whatever it
    has built (the hand models), so they start without importing anything. A multi-threaded
    process (one running rclpy, a progress bar's monitor thread) must not fork: a lock another
    thread holds would stay locked in the child. It gets ``spawn``, slower to start (each worker
    imports the core). Ask before starting threads of one's own (e.g. a progress bar).
    """
    fork_ok = "fork" in mp.get_all_start_methods() and threading.active_count() == 1
    return mp.get_context("fork" if fork_ok else "spawn")
