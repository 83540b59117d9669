"""A node stage's bounded input queue, worked off on its own thread (issue 18 item 5).

A subscription callback only :meth:`InputQueue.put` s the message (microseconds), so the
executor keeps taking messages, parameter requests and object updates while the stage
computes. When the stage cannot keep up, inputs that waited longer than ``max_age_s`` are
skipped when their turn comes, and beyond ``depth`` waiting the oldest is dropped; both are
counted (:attr:`InputQueue.skipped`, logged once). So the lag stays bounded by ``max_age_s``
plus one input's time and no backlog grows, while a short burst of fresh inputs (a bag
player catching up, a burst on the network) is worked off whole instead of cut to its tail. (rclpy's events executor
cannot hand a callback the message info with its sequence numbers, so the count is kept
here rather than read from DDS.)
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any


class InputQueue:
    """Inputs processed in order by ``process`` on a worker thread; at most ``depth`` waiting.

    Every input put is either processed or skipped (:attr:`received` = :attr:`processed` +
    :attr:`skipped` once :meth:`close` has returned).

    ``bad`` is the node's :class:`~handgrasp_ros.nodes.bad_input.BadInputLog`: the first skip
    and the first unexpected error are logged there; ``process`` handles its own bad input.
    """

    def __init__(self, name: str, process: Callable[[Any], None], depth: int, bad,
                 max_age_s: float | None = None) -> None:
        if depth < 1:
            raise ValueError(f"depth must be >= 1, got {depth}")
        if max_age_s is not None and not max_age_s > 0:
            raise ValueError(f"max_age_s must be > 0, got {max_age_s}")
        self.name = name
        self.depth = int(depth)
        self.max_age_ns = None if max_age_s is None else int(max_age_s * 1e9)
        self.received = 0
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
            self.received += 1
            if len(self._items) >= self.depth:
                self._items.popleft()
                self._skip()
            self._items.append((time.monotonic_ns(), item))
            self._cond.notify()

    def _skip(self) -> None:
        self.skipped += 1
        age = "" if self.max_age_ns is None else f", or waiting longer than {self.max_age_ns / 1e9:g} s"
        self._bad.warn_once(f"skipped stale {self.name}",
                            f"the stage fell behind: it skips the oldest waiting {self.name} "
                            f"(beyond {self.depth} waiting{age}) to take the newest")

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
                arrived, item = self._items.popleft()
                if self.max_age_ns is not None and time.monotonic_ns() - arrived > self.max_age_ns:
                    self._skip()
                    continue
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
