"""InputQueue: a stage's bounded queue worked off on a thread (issue 18 item 5)."""

from __future__ import annotations

import threading
import time

from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.input_queue import InputQueue


class _Log:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, text: str) -> None:
        self.lines.append(text)


def test_a_slow_stage_keeps_the_newest_and_counts_the_rest():
    log = _Log()
    gate = threading.Event()
    done: list[int] = []

    def process(i: int) -> None:
        gate.wait(5)
        done.append(i)

    q = InputQueue("joint state", process, depth=3, bad=BadInputLog(log))
    q.put(0)
    time.sleep(0.1)  # the worker holds 0 at the gate
    for i in range(1, 101):
        q.put(i)
    gate.set()
    q.close()
    assert done == [0, 98, 99, 100]
    assert q.skipped == 97 and q.processed == 4 and q.received == 101
    assert sum("skipped stale joint state" in line for line in log.lines) == 1


def test_an_error_in_the_stage_is_counted_and_the_worker_goes_on():
    log = _Log()
    done: list[int] = []

    def process(i: int) -> None:
        if i == 1:
            raise KeyError(99)
        done.append(i)

    bad = BadInputLog(log)
    q = InputQueue("cloud", process, depth=10, bad=bad)
    for i in range(4):
        q.put(i)
    q.close()
    assert done == [0, 2, 3]
    assert bad.counts["cloud (internal error)"] == 1 and "KeyError: 99" in log.lines[0]


def test_inputs_older_than_max_age_are_skipped_a_fresh_burst_is_kept():
    log = _Log()
    gate = threading.Event()
    done: list[int] = []

    def process(i: int) -> None:
        if i == 0:
            gate.wait(5)
        done.append(i)

    q = InputQueue("joint state", process, depth=1000, bad=BadInputLog(log), max_age_s=0.2)
    q.put(0)
    time.sleep(0.05)  # the worker holds 0 at the gate
    for i in range(1, 6):
        q.put(i)
    time.sleep(0.4)  # 1..5 are now older than 0.2 s
    gate.set()
    time.sleep(0.1)
    for i in range(100, 170):  # a burst of fresh inputs, deeper than the old depth of 20: kept whole
        q.put(i)
    q.close()
    assert done == [0] + list(range(100, 170))
    assert q.skipped == 5 and q.processed == 71
    assert sum("skipped stale joint state" in line for line in log.lines) == 1
