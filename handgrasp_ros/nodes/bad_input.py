"""Bad input handling shared by every node: log a reason once, count, drop, keep running."""

from __future__ import annotations

from collections import Counter


class BadInputLog:
    """Counts dropped messages per reason kind and logs each kind once.

    ``logger`` is an rclpy logger (anything with ``.warning(str)``). The first
    message of each kind is logged with its full reason; later ones of the same
    kind are only counted (``counts``), so a NaN stream cannot flood the log.
    """

    def __init__(self, logger) -> None:
        self._logger = logger
        self.counts: Counter[str] = Counter()
        self.warnings: Counter[str] = Counter()

    def drop(self, kind: str, reason: str) -> None:
        self.counts[kind] += 1
        if self.counts[kind] == 1:
            self._logger.warning(f"dropped {kind}: {reason} (further drops of this kind are counted, not logged)")

    def warn_once(self, kind: str, reason: str) -> None:
        """Log a kind of accepted-but-adjusted input once (e.g. a clamped fold); count it."""
        self.warnings[kind] += 1
        if self.warnings[kind] == 1:
            self._logger.warning(f"{kind}: {reason} (further occurrences are counted, not logged)")

    @property
    def total(self) -> int:
        return sum(self.counts.values())
