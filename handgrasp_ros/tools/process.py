"""One node in its own process (own session and log file), stopped with SIGINT, then SIGKILL.

Used by the demo, the example generator, the benchmarks and the integration tests.
"""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path


class NodeProcess:
    """A running node: ``argv`` started in a new session, stdout and stderr to ``log``."""

    def __init__(self, name: str, argv: Sequence[str], env: Mapping[str, str], log: Path) -> None:
        self.name, self.log_path = name, Path(log)
        self._fh = open(self.log_path, "w")
        self.proc = subprocess.Popen(list(argv), env=dict(env), stdout=self._fh, stderr=subprocess.STDOUT,
                                     start_new_session=True)
        self._interrupted = False

    def alive(self) -> bool:
        return self.proc.poll() is None

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def interrupt(self) -> None:
        """SIGINT to the process group, once (a second SIGINT makes a node exit at once)."""
        if self.proc.poll() is None and not self._interrupted:
            os.killpg(self.proc.pid, signal.SIGINT)
            self._interrupted = True

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT (unless already sent), SIGKILL after ``timeout`` s; returns the exit code."""
        if self.proc.poll() is None:
            self.interrupt()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self._fh.close()
        return self.proc.returncode
