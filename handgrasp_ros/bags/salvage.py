"""Read an MCAP recording that was never finalised (recorder killed): every complete chunk.

A killed recorder leaves no summary, no footer and no metadata.yaml, so indexed readers
(rosbags, ``ros2 bag``) refuse the file. The MCAP data section is still a plain record stream:
read it with ``mcap``'s streaming reader and stop at the first truncated record.
"""

from __future__ import annotations

from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from handgrasp_ros.bags.reader import BagMessage
from handgrasp_ros.exceptions import BagError


def mcap_file(path: str | Path) -> Path:
    """The .mcap file of a bag folder (or ``path`` itself when it is a file)."""
    path = Path(path)
    if path.is_file():
        return path
    files = sorted(path.glob("*.mcap")) if path.is_dir() else []
    if not files:
        raise BagError(f"no .mcap file in {path}")
    return files[0]


def salvage_mcap(path: str | Path) -> tuple[list[BagMessage], bool]:
    """``(messages in file order, complete)``: ``complete`` is False when the file ends mid-record."""
    file = mcap_file(path)
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    out: list[BagMessage] = []
    complete = True
    with open(file, "rb") as f:
        try:
            for rec in StreamReader(f).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    channels[rec.id] = (rec.topic, schemas.get(rec.schema_id, ""))
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    topic, msgtype = channels[rec.channel_id]
                    out.append(BagMessage(topic, msgtype, rec.log_time, bytes(rec.data)))
        except (McapError, EOFError, ValueError) as e:
            if not out and not channels:
                raise BagError(f"{file} is not a readable MCAP file: {e}") from None
            complete = False
    return out, complete
