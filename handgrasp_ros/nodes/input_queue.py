"""A node stage's bounded input queue, worked off on its own thread (issue 18 item 5).

A subscription callback only :meth:`InputQueue.put` s the message (microseconds), so the
executor keeps taking messages, parameter requests and object updates while the stage
computes. When the stage cannot keep up, the queue keeps the newest ``depth`` inputs: the
oldest is dropped and counted (:attr:`InputQueue.skipped`, logged once), so the lag stays
bounded by ``depth x`` the time per input and no backlog grows. (rclpy's events executor
cannot hand a callback the message info with its sequence numbers, so the count is kept
here rather than read from DDS.)
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from typing import Any


class InputQueue:
    """Inputs processed in order by ``process`` on a worker thread; at most ``depth`` waiting.

    ``bad`` is the node's :class:`~handgrasp_ros.nodes.bad_input.BadInputLog`: the first skip
    and the first unexpected error are logged there; ``process`` handles its own bad input.
    """

    def __init__(self, name: str, process: Callable[[Any], None], depth: int, bad) -> None:
        if depth < 1:
            raise ValueError(f"depth must be >= 1, got {depth}")
        self.name = name
        self.depth = int(depth)
        self.skipped = 0
        self.processed = 0
        self._process = process
        self._bad = bad
        self._items: deque = deque()
        self._cond = threading.Condition()
        self._stop = False
        self._busy = False
        self._thread = threading.Thread(target=self._run, name=f"{name}_worker", daemon=True)
        self._thread.start()

    def put(self, item: Any) -> None:
        with self._cond:
            if len(self._items) >= self.depth:
                self._items.popleft()
                self.skipped += 1
                self._bad.warn_once(f"skipped stale {self.name}",
                                    f"the stage fell behind: it skips the oldest waiting {self.name} "
                                    f"(queue depth {self.depth}) to take the newest")
            self._items.append(item)
            self._cond.notify()

    def idle(self) -> bool:
        """True when nothing waits and nothing is being processed."""
        with self._cond:
            return not self._items and not self._busy

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._items and not self._stop:
                    self._cond.wait()
                if not self._items:
                    return
                item = self._items.popleft()
                self._busy = True
            try:
                self._process(item)
                self.processed += 1
            except Exception as e:  # a bug must not end the stage: log once, count, go on
                self._bad.drop(f"{self.name} (internal error)", f"{type(e).__name__}: {e}")
            finally:
                with self._cond:
                    self._busy = False

    def close(self, timeout: float = 10.0) -> None:
        """Process what is queued, then stop the worker."""
        with self._cond:
            self._stop = True
            self._cond.notify()
        self._thread.join(timeout)
