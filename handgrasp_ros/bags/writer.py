"""Write rosbag2 bags (metadata version 9) with rosbags: MCAP with small chunks, or sqlite3.

rosbags' MCAP storage buffers one chunk (up to 1 MiB) in memory and only writes it when the
chunk is full. A recorder killed mid-recording would lose all of that, so ``BagWriter`` closes a
chunk once it holds ``chunk_bytes`` or is ``flush_interval`` seconds old (and on ``flush()``) and
flushes the file: a SIGKILL then loses at most the last partial chunk, and the file reads back
with any streaming MCAP reader (``salvage_mcap``) up to its last complete chunk.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.rosbag2.storage_mcap import McapWriter

from handgrasp_ros.bags.typedefs import message_definition
from handgrasp_ros.exceptions import BagError


class _ChunkedMcapWriter(McapWriter):
    """rosbags' MCAP storage, closing chunks by size or age and flushing each to the file."""

    chunk_bytes: int = 64 * 1024
    flush_interval: float = 0.5

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._chunk_opened = time.monotonic()

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        super().write(connection, timestamp, data)
        if self.chunk.bio.tell() >= self.chunk_bytes or time.monotonic() - self._chunk_opened >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Write the pending chunk (if it holds messages) and flush the file to the OS."""
        if self.chunk.msgs:
            self.close_chunk()
        self._chunk_opened = time.monotonic()
        self.bio.flush()


class BagWriter:
    """A rosbag2 bag being written: ``add_topic`` each topic, ``write`` raw CDR bytes, ``close``.

    ``storage`` is ``"mcap"`` (default) or ``"sqlite3"``. The folder ``path`` must not exist.
    Use as a context manager, or call ``close()`` (finalise: index, summary, metadata.yaml).
    """

    def __init__(self, path: str | Path, storage: str = "mcap", chunk_bytes: int = 64 * 1024,
                 flush_interval: float = 0.5) -> None:
        plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise BagError(f"unknown bag storage {storage!r}: use 'mcap' or 'sqlite3'")
        self.path = Path(path)
        storage_cls = type("ChunkedMcap", (_ChunkedMcapWriter,),
                           {"chunk_bytes": int(chunk_bytes), "flush_interval": float(flush_interval)})
        if self.path.exists():
            raise BagError(f"bag {self.path} exists already; bags are never overwritten")
        self._writer = Writer(self.path, version=9, storage_plugin=plugins[storage])
        self._writer.STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: storage_cls}
        try:
            self._writer.open()
        except (WriterError, OSError) as e:
            raise BagError(f"cannot create bag {self.path}: {e}") from None
        self._connections: dict[str, Connection] = {}
        self.counts: dict[str, int] = {}
        self._closed = False

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> message type of every added topic."""
        return {t: c.msgtype for t, c in self._connections.items()}

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] = ()) -> None:
        """Register a topic with its type (definition and hash from the typestore) and offered QoS."""
        if topic in self._connections:
            raise BagError(f"topic {topic} is already in bag {self.path}")
        msgdef, rihs01 = message_definition(msgtype)
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01=rihs01, offered_qos_profiles=list(qos))
        self.counts[topic] = 0

    def write(self, topic: str, log_time_ns: int, data: bytes | memoryview) -> None:
        """Append one serialised (CDR) message of an added topic at ``log_time_ns``."""
        conn = self._connections.get(topic)
        if conn is None:
            raise BagError(f"topic {topic} was not added to bag {self.path}")
        self._writer.write(conn, int(log_time_ns), data)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Make everything written so far durable against a crash (MCAP: close the chunk)."""
        storage = self._writer.storage
        if isinstance(storage, _ChunkedMcapWriter):
            storage.flush()

    def close(self) -> None:
        """Finalise the bag: index, summary and metadata.yaml. Idempotent."""
        if not self._closed:
            self._closed = True
            self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
