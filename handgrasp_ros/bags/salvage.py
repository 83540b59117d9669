"""Read an MCAP recording that was never finalised (recorder killed): every complete chunk.

A killed recorder leaves no summary, no footer and no metadata.yaml, so indexed readers
(rosbags, ``ros2 bag``) refuse the file. The MCAP data section is still a plain record stream:
read it with ``mcap``'s streaming reader and stop at the first truncated record.

``salvage_mcap(bag)`` returns the messages; ``salvage_to_bag(bag, out)`` writes them to a new,
finalised bag (index, summary, metadata.yaml, each topic's offered QoS as recorded) that every
reader opens. CLI: ``python -m handgrasp_ros.bags.salvage BAG [OUT]`` (OUT defaults to
``BAG_salvaged``; never overwritten); exit 0, or 2 with one line for a file that is not MCAP.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import parse_qos

from handgrasp_ros.bags.reader import BagMessage
from handgrasp_ros.exceptions import BagError


@dataclass(frozen=True)
class _Channel:
    topic: str
    msgtype: str
    qos: tuple[Qos, ...]


def mcap_file(path: str | Path) -> Path:
    """The .mcap file of a bag folder (or ``path`` itself when it is a file)."""
    path = Path(path)
    if path.is_file():
        return path
    files = sorted(path.glob("*.mcap")) if path.is_dir() else []
    if not files:
        raise BagError(f"no .mcap file in {path}")
    return files[0]


def _stream(path: str | Path) -> tuple[dict[int, _Channel], list[BagMessage], bool]:
    file = mcap_file(path)
    schemas: dict[int, str] = {}
    channels: dict[int, _Channel] = {}
    out: list[BagMessage] = []
    complete = True
    with open(file, "rb") as f:
        try:
            for rec in StreamReader(f).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    try:
                        qos = tuple(parse_qos(rec.metadata.get("offered_qos_profiles", "") or []))
                    except Exception:  # noqa: BLE001 - unreadable QoS metadata: keep the messages
                        qos = ()
                    channels[rec.id] = _Channel(rec.topic, schemas.get(rec.schema_id, ""), qos)
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    c = channels[rec.channel_id]
                    out.append(BagMessage(c.topic, c.msgtype, rec.log_time, bytes(rec.data)))
        except (McapError, EOFError, ValueError) as e:
            if not out and not channels:
                raise BagError(f"{file} is not a readable MCAP file: {e}") from None
            complete = False
    return channels, out, complete


def salvage_mcap(path: str | Path) -> tuple[list[BagMessage], bool]:
    """``(messages in file order, complete)``: ``complete`` is False when the file ends mid-record."""
    _, msgs, complete = _stream(path)
    return msgs, complete


def salvage_to_bag(path: str | Path, out: str | Path, storage: str = "mcap") -> tuple[dict[str, int], bool]:
    """Write every complete message of the recording ``path`` to a new finalised bag ``out``.

    Returns ``(messages per topic, complete)``; ``out`` must not exist (bags are never overwritten)."""
    from handgrasp_ros.bags.writer import BagWriter

    channels, msgs, complete = _stream(path)
    with BagWriter(out, storage=storage) as w:
        for c in channels.values():
            if c.topic not in w.topics:
                w.add_topic(c.topic, c.msgtype, c.qos)
        for m in msgs:
            w.write(m.topic, m.log_time_ns, m.data)
        counts = dict(w.counts)
    return counts, complete


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m handgrasp_ros.bags.salvage",
                                 description="Rewrite a killed (unfinalised) MCAP recording as a finalised bag.")
    ap.add_argument("bag", type=Path, help="the recording's folder or .mcap file")
    ap.add_argument("out", type=Path, nargs="?", help="the new bag folder (default: BAG_salvaged)")
    a = ap.parse_args(argv)
    out = a.out or a.bag.with_name(a.bag.name.removesuffix(".mcap") + "_salvaged")
    try:
        counts, complete = salvage_to_bag(a.bag, out)
    except BagError as e:
        print(f"salvage: error: {e}", file=sys.stderr)
        return 2
    print(f"salvage: {sum(counts.values())} messages on {len(counts)} topics written to {out}"
          + ("" if complete else " (the recording ended mid-record: its last partial chunk is lost)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
