"""Read rosbag2 bags (a bag folder with metadata.yaml, or a single .mcap / .db3 file) with rosbags.

Every way a bag can be unreadable (missing, no metadata, truncated, corrupt, unknown storage)
surfaces as one ``BagError`` whose message names the bag and the cause, at ``open`` where the
storage can tell, else while iterating.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import NamedTuple

from rosbags.interfaces import Connection, ConnectionExtRosbag2, Qos
from rosbags.rosbag2 import Reader

from handgrasp_ros.exceptions import BagError


class BagMessage(NamedTuple):
    """One recorded message: its topic, type, log time (ns) and CDR bytes."""

    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes


@dataclass(frozen=True)
class BagTopic:
    """A topic of a bag: its type, message count and the QoS profiles its publishers offered."""

    name: str
    msgtype: str
    count: int
    qos: list[Qos] = field(default_factory=list)


def _cause(e: BaseException) -> str:
    text = str(e).strip() or type(e).__name__
    return " ".join(text.split())


class BagReader:
    """An open bag: ``topics`` (name -> ``BagTopic``), ``messages()`` in log-time order."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f"bag {self.path} does not exist")
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except Exception as e:  # rosbags raises ReaderError, FileNotFoundError, struct/yaml errors, ...
            hint = " (truncated or corrupt: a recording that was killed has no index; salvage_mcap reads it)" \
                if "magic" in str(e).lower() else ""
            raise BagError(f"cannot read bag {self.path}: {_cause(e)}{hint}") from None
        self.topics: dict[str, BagTopic] = {}
        self._conns: dict[str, list[Connection]] = {}
        for conn in self._reader.connections:
            qos = list(conn.ext.offered_qos_profiles) if isinstance(conn.ext, ConnectionExtRosbag2) else []
            self._conns.setdefault(conn.topic, []).append(conn)
            old = self.topics.get(conn.topic)
            self.topics[conn.topic] = BagTopic(conn.topic, conn.msgtype,
                                               conn.msgcount + (old.count if old else 0),
                                               (old.qos if old else []) + qos)

    @property
    def start_ns(self) -> int:
        return int(self._reader.start_time) if self.message_count else 0

    @property
    def end_ns(self) -> int:
        return int(self._reader.end_time) if self.message_count else 0

    @property
    def message_count(self) -> int:
        return int(self._reader.message_count)

    def messages(self, topics: Collection[str] | None = None) -> Iterator[BagMessage]:
        """The messages (of ``topics``, default all) in log-time order; ``BagError`` if corrupt."""
        conns = [c for t, cs in self._conns.items() if topics is None or t in topics for c in cs]
        if not conns:
            return
        try:
            for conn, t, data in self._reader.messages(connections=conns):
                yield BagMessage(conn.topic, conn.msgtype, int(t), bytes(data))
        except BagError:
            raise
        except Exception as e:
            raise BagError(f"bag {self.path} is corrupt: {_cause(e)}") from None

    def close(self) -> None:
        try:
            self._reader.close()
        except Exception:
            pass

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
