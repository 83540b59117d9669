"""Compare two bags message by message, with numeric tolerances (no rclpy).

``compare_bags(actual, expected, tolerances) -> CompareReport``: both bags are read with the
core :class:`~handgrasp_ros.bags.BagReader` and deserialised with rosbags' Jazzy typestore.

How messages are matched (header stamps are *not* compared: a replay gets fresh stamps from
cable_node's clock, so they differ between runs):

* Messages with a ``header`` are matched by **stamp rank**: every distinct header stamp of the
  compared topics of a bag gets its rank (0, 1, 2, ... in time order), and the messages of a
  topic with rank k in ``actual`` are matched with those of rank k in ``expected``. Each input
  of the suite gives one cable_node stamp that every downstream output copies, so rank k is
  "the outputs of the k-th input" in both bags, whatever the clock said. A rank with several
  messages on one topic is matched as a set: each expected message with the actual one it agrees with best.
* Messages without a header (``std_msgs/Float64``, ``Bool``) are matched by order within
  their topic (the n-th with the n-th).

Fields are flattened to paths (``poses[2].position.x``, ``status[0].values[cable_tension_N]``,
``points[3].normal_x`` for PointCloud2, decoded by its field table). Floats agree when
``|a - b| <= atol`` of the first matching tolerance rule (NaN equals NaN); integers, booleans and
strings must be equal; diagnostic key-values that read as numbers are compared as floats. Some
paths are ignored by default (header stamps, the verdict's solve time). The report lists every
mismatch, one line each.

CLI: ``python -m handgrasp_ros.bags.compare ACTUAL EXPECTED [--tol TOPIC:FIELD=ATOL ...]
[--ignore TOPIC:FIELD ...] [--topics T ...] [--since-first TOPIC] [--max-lines N]``; exit 0 equal, 1 different (one
line per mismatch on stdout), 2 bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections import defaultdict
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from handgrasp_ros.bags.qos import is_latched
from handgrasp_ros.bags.reader import BagReader
from handgrasp_ros.bags.typedefs import typestore
from handgrasp_ros.exceptions import BagError
from handgrasp_ros.point_cloud import cloud_dtype

# ---------------------------------------------------------------------------- tolerances


@dataclass(frozen=True)
class Tolerances:
    """Absolute tolerances by (topic glob, field-path glob), first match wins; ignored paths.

    Globs: ``*`` matches anything (also ``.`` and ``[``); every other character is literal.

    ``rules`` entries are ``(topic_glob, path_glob, atol)``; ``ignore`` entries
    ``(topic_glob, path_glob)``; floats matched by no rule use ``default_atol``.
    """

    rules: tuple[tuple[str, str, float], ...] = ()
    ignore: tuple[tuple[str, str], ...] = ()
    default_atol: float = 1e-9

    def atol(self, topic: str, path: str) -> float:
        return _atol(self, topic, path)

    def ignored(self, topic: str, path: str) -> bool:
        return _ignored(self, topic, path)

    def _atol(self, topic: str, path: str) -> float:
        for t, p, tol in self.rules:
            if fnmatchcase(topic, t) and fnmatchcase(path, p):
                return tol
        return self.default_atol

    def _ignored(self, topic: str, path: str) -> bool:
        return any(fnmatchcase(topic, t) and fnmatchcase(path, p) for t, p in self.ignore)

    def with_rules(self, rules: Iterable[tuple[str, str, float]] = (),
                   ignore: Iterable[tuple[str, str]] = ()) -> Tolerances:
        """These tolerances with ``rules`` taking precedence and ``ignore`` added."""
        return Tolerances(tuple(rules) + self.rules, self.ignore + tuple(ignore), self.default_atol)


@lru_cache(maxsize=1024)
def _glob_re(pattern: str) -> re.Pattern:
    return re.compile(".*".join(re.escape(part) for part in pattern.split("*")) + r"\Z", re.S)


def fnmatchcase(text: str, pattern: str) -> bool:
    """Glob match where only ``*`` is special (brackets in field paths are literal)."""
    return _glob_re(pattern).match(text) is not None


@lru_cache(maxsize=65536)
def _atol(tol: Tolerances, topic: str, path: str) -> float:
    return tol._atol(topic, path)


@lru_cache(maxsize=65536)
def _ignored(tol: Tolerances, topic: str, path: str) -> bool:
    return tol._ignored(topic, path)


#: The suite's outputs: 1e-9 rad for joint angles and folds, 1e-6 m for fingertips and contact
#: geometry, 1e-5 (N, N m, and the verdict's numbers) for forces and tension; exact for
#: booleans, levels, names, messages and integer fields.
DEFAULT_TOLERANCES = Tolerances(
    rules=(
        ("*joint_states", "position*", 1e-9),
        ("/hand/fold", "*", 1e-9),
        ("*/fingertips", "*", 1e-6),
        ("/grasp/contacts", "*", 1e-6),
        ("/grasp/wrench/*", "*", 1e-5),
        ("/grasp/cable_tension", "*", 1e-5),
        ("/grasp/verdict", "*", 1e-5),
        ("/grasp/markers", "*", 1e-5),
    ),
    ignore=(
        ("*", "header.stamp.*"),
        ("*", "markers[*].header.stamp.*"),
        ("/grasp/verdict", "status[*].values[solve_time_ms]"),
    ),
)

# ---------------------------------------------------------------------------- flattening

def _plain(obj: Any) -> Any:
    """A rosbags message as nested dicts / lists of Python scalars."""
    fields = getattr(obj, "__dataclass_fields__", None)
    if fields is not None:
        return {name: _plain(getattr(obj, name)) for name in fields if not name.startswith("__")}
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (list, tuple)):
        return [x if isinstance(x, (str, int, float)) else _plain(x) for x in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _decode_cloud(d: dict) -> dict:
    """PointCloud2 as a dict with ``points`` (one dict per point) instead of the packed ``data``."""
    out = {k: v for k, v in d.items() if k != "data"}
    try:
        # the one field-table decoder (handgrasp_ros.point_cloud), as the nodes read clouds
        dtype = cloud_dtype([(f["name"], f["offset"], f["datatype"]) for f in d["fields"]], int(d["point_step"]),
                            bool(d["is_bigendian"]))
        n = int(d["width"]) * int(d["height"])
        arr = np.frombuffer(bytes(bytearray(d["data"]))[: n * int(d["point_step"])], dtype=dtype, count=n)
        out["points"] = [{name: arr[name][i].item() for name in dtype.names} for i in range(n)]
    except (KeyError, ValueError, TypeError) as e:
        out["data"] = d.get("data")
        out["points_error"] = f"cannot decode point cloud: {e}"
    return out


def _number(text: str) -> float | None:
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def flatten(msg: Any, msgtype: str = "") -> dict[str, Any]:
    """Path -> scalar of a (plain or rosbags) message; clouds and key-values made comparable."""
    d = msg if isinstance(msg, dict) else _plain(msg)
    if msgtype == "sensor_msgs/msg/PointCloud2":
        d = _decode_cloud(d)
    out: dict[str, Any] = {}

    def walk(v: Any, path: str) -> None:
        if isinstance(v, dict):
            if set(v) == {"key", "value"} and isinstance(v["key"], str):  # diagnostic_msgs/KeyValue
                num = _number(v["value"])
                out[path] = num if num is not None and v["value"].strip().lower() not in ("true", "false") else v["value"]
                return
            for k, x in v.items():
                walk(x, f"{path}.{k}" if path else k)
        elif isinstance(v, list):
            keyed = v and all(isinstance(x, dict) and set(x) == {"key", "value"} for x in v)
            out[f"{path}.__len__"] = len(v)
            for i, x in enumerate(v):
                if isinstance(x, (int, float, str)):
                    out[f"{path}[{i}]"] = x
                else:
                    walk(x, f"{path}[{x['key']}]" if keyed else f"{path}[{i}]")
        else:
            out[path] = v

    walk(d, "")
    return out


def _stamp(flat: dict[str, Any]) -> tuple[int, int] | None:
    if "header.stamp.sec" in flat and "header.stamp.nanosec" in flat:
        return int(flat["header.stamp.sec"]), int(flat["header.stamp.nanosec"])
    return None


# ---------------------------------------------------------------------------- report


@dataclass(frozen=True)
class Mismatch:
    """One difference: topic, which message (``#k`` = stamp rank k, ``[n]`` = n-th), the field."""

    topic: str
    where: str
    path: str
    detail: str

    def __str__(self) -> str:
        loc = f"{self.topic} {self.where}".strip()
        return f"{loc}: {self.path}: {self.detail}" if self.path else f"{loc}: {self.detail}"


@dataclass
class CompareReport:
    """``equal`` when there is no mismatch; ``counts`` topic -> (actual, expected) messages."""

    actual: str
    expected: str
    mismatches: list[Mismatch] = field(default_factory=list)
    counts: dict[str, tuple[int, int]] = field(default_factory=dict)
    compared: int = 0

    @property
    def equal(self) -> bool:
        return not self.mismatches

    def lines(self) -> list[str]:
        return [str(m) for m in self.mismatches]

    def topics_with_mismatches(self) -> set[str]:
        return {m.topic for m in self.mismatches}

    def summary(self) -> str:
        total = sum(a for a, _ in self.counts.values())
        if self.equal:
            return f"equal: {self.compared} message pairs on {len(self.counts)} topics ({total} messages)"
        return (f"different: {len(self.mismatches)} mismatches on {len(self.topics_with_mismatches())} of "
                f"{len(self.counts)} topics ({self.compared} message pairs compared)")


# ---------------------------------------------------------------------------- comparison


@dataclass
class _Topic:
    msgtype: str
    flats: list[dict[str, Any] | None]  # None: did not deserialise
    errors: list[str]


def _read(path: str | Path, topics: Collection | None, since_first: str | None = None) -> dict[str, _Topic]:
    store = typestore()
    out: dict[str, _Topic] = {}
    with BagReader(path) as reader:
        for name, info in reader.topics.items():
            if topics is None or name in topics:
                out[name] = _Topic(info.msgtype, [], [])
        t0 = None
        if since_first is not None:
            t0 = next((m.log_time_ns for m in reader.messages({since_first})), None)
            if t0 is None:
                raise BagError(f"bag {path} has no message on {since_first} (the since_first topic)")
        latched = {name for name, info in reader.topics.items() if is_latched(info.qos)}
        for m in reader.messages(set(out)):
            if t0 is not None and m.log_time_ns < t0 and m.topic in latched:
                # a latched message left over from before this recording; other topics keep every
                # message: an output of the first input can reach the recorder before that input
                # does (seen: /hand/fingertips logged 2.3 ms before the /hand/joint_states it came from)
                continue
            t = out[m.topic]
            try:
                t.flats.append(flatten(store.deserialize_cdr(m.data, m.msgtype), m.msgtype))
                t.errors.append("")
            except Exception as e:  # unknown type, bad CDR: reported per message
                t.flats.append(None)
                t.errors.append(f"cannot deserialise {m.msgtype}: {' '.join(str(e).split()) or type(e).__name__}")
    return out



def _values_differ(a: Any, b: Any, atol: float) -> str | None:
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return None if a == b and type(a) is type(b) else f"actual {a!r} != expected {b!r}"
    if isinstance(a, float) or isinstance(b, float):
        fa, fb = float(a), float(b)
        if math.isnan(fa) and math.isnan(fb):
            return None
        if fa == fb or abs(fa - fb) <= atol:
            return None
        return f"actual {fa!r} != expected {fb!r} (|diff| {abs(fa - fb):.3g} > tol {atol:g})"
    return None if a == b else f"actual {a!r} != expected {b!r}"


def _diff_messages(topic: str, a: dict, e: dict, tol: Tolerances) -> list[tuple[str, str]]:
    diffs = []
    if a.keys() == e.keys():  # the usual case: same layout, compare values only
        for path, va in a.items():
            ve = e[path]
            if va == ve and type(va) is type(ve) or tol.ignored(topic, path):
                continue
            d = _values_differ(va, ve, tol.atol(topic, path))
            if d:
                diffs.append((path, d))
        return diffs
    for path in sorted(set(a) | set(e)):
        if tol.ignored(topic, path):
            continue
        if path not in a:
            diffs.append((path, f"missing in actual (expected {e[path]!r})"))
        elif path not in e:
            diffs.append((path, f"not in expected (actual {a[path]!r})"))
        else:
            d = _values_differ(a[path], e[path], tol.atol(topic, path))
            if d:
                diffs.append((path, d))
    return diffs


def _stamp_ranks(bag: dict[str, _Topic]) -> dict[tuple[int, int], int]:
    stamps = {s for t in bag.values() for f in t.flats if f is not None and (s := _stamp(f)) is not None}
    return {s: i for i, s in enumerate(sorted(stamps))}


def _groups(t: _Topic, ranks: dict) -> tuple[dict[Any, list[int]], bool]:
    """Message indices by match key (stamp rank, or order); second: whether stamps are used."""
    stamped = any(f is not None and _stamp(f) is not None for f in t.flats)
    groups: dict[Any, list[int]] = defaultdict(list)
    for i, f in enumerate(t.flats):
        if stamped and f is not None and _stamp(f) is not None:
            groups[("#", ranks[_stamp(f)])].append(i)
        else:
            groups[("[]", i)].append(i)
    return groups, stamped


def compare_bags(actual: str | Path, expected: str | Path, tolerances: Tolerances | None = None,
                 topics: Iterable[str] | None = None, since_first: str | None = None) -> CompareReport:
    """Compare the messages of ``actual`` with ``expected`` (see the module doc for the matching).

    ``topics`` restricts the comparison (default: every topic of either bag; stamp ranks are then
    taken over these topics only). ``since_first``: in each bag, ignore the messages of latched
    (transient-local) topics logged before the first message on this topic: a recorder started on
    a running suite receives the last message of every latched topic (``/grasp/force_closure``)
    from before the replay, e.g. ``since_first="/hand/fold"`` drops it. Raises ``BagError`` when a bag cannot be read.
    """
    tol = tolerances or DEFAULT_TOLERANCES
    wanted = set(topics) if topics is not None else None
    bag_a, bag_e = _read(actual, wanted, since_first), _read(expected, wanted, since_first)
    report = CompareReport(str(actual), str(expected))
    ranks_a, ranks_e = _stamp_ranks(bag_a), _stamp_ranks(bag_e)
    for name in sorted(set(bag_a) | set(bag_e)):
        ta, te = bag_a.get(name), bag_e.get(name)
        report.counts[name] = (len(ta.flats) if ta else 0, len(te.flats) if te else 0)
        if ta is None or te is None:
            only, t = ("expected", te) if ta is None else ("actual", ta)
            report.mismatches.append(Mismatch(name, "", "", f"topic only in {only} ({len(t.flats)} messages)"))
            continue
        if ta.msgtype != te.msgtype:
            report.mismatches.append(Mismatch(name, "", "", f"type {ta.msgtype} != expected {te.msgtype}"))
            continue
        for t, which in ((ta, "actual"), (te, "expected")):
            for i, err in enumerate(t.errors):
                if err:
                    report.mismatches.append(Mismatch(name, f"[{i}]", "", f"{which}: {err}"))
        ga, _ = _groups(ta, ranks_a)
        ge, _ = _groups(te, ranks_e)
        for key in sorted(set(ga) | set(ge), key=lambda k: (k[0], k[1])):
            where = f"#{key[1]}" if key[0] == "#" else f"[{key[1]}]"
            ia = [i for i in ga.get(key, []) if ta.flats[i] is not None]
            ie = [i for i in ge.get(key, []) if te.flats[i] is not None]
            if len(ia) != len(ie):
                report.mismatches.append(Mismatch(name, where, "", f"{len(ia)} messages in actual, {len(ie)} expected"))
            left = list(ia)
            for j in ie:
                if not left:
                    break
                best, best_diffs = None, None
                for i in left:  # the actual message agreeing best (sets of same-stamp messages)
                    diffs = _diff_messages(name, ta.flats[i], te.flats[j], tol)
                    if best_diffs is None or len(diffs) < len(best_diffs):
                        best, best_diffs = i, diffs
                    if not diffs:
                        break
                left.remove(best)
                report.compared += 1
                for path, detail in best_diffs:
                    report.mismatches.append(Mismatch(name, where, path, detail))
    return report


# ---------------------------------------------------------------------------- CLI


def _parse_tol(text: str) -> tuple[str, str, float]:
    spec, sep, value = text.rpartition("=")
    topic, sep2, path = spec.partition(":")
    if not sep or not sep2 or not topic or not path:
        raise ValueError(f"--tol {text!r} is not TOPIC:FIELD=ATOL (globs allowed)")
    atol = float(value)
    if not atol >= 0:
        raise ValueError(f"--tol {text!r}: tolerance must be >= 0")
    return topic, path, atol


def _parse_ignore(text: str) -> tuple[str, str]:
    topic, sep, path = text.partition(":")
    if not sep or not topic or not path:
        raise ValueError(f"--ignore {text!r} is not TOPIC:FIELD (globs allowed)")
    return topic, path


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m handgrasp_ros.bags.compare",
                                 description="Compare two rosbag2 bags message by message (stamps matched by rank).")
    ap.add_argument("actual")
    ap.add_argument("expected")
    ap.add_argument("--tol", action="append", default=[], metavar="TOPIC:FIELD=ATOL",
                    help="absolute tolerance for matching fields (globs), before the defaults")
    ap.add_argument("--ignore", action="append", default=[], metavar="TOPIC:FIELD", help="do not compare these fields")
    ap.add_argument("--topics", nargs="+", help="compare only these topics")
    ap.add_argument("--since-first", metavar="TOPIC",
                    help="ignore latched topics' messages logged before the first one on TOPIC (stale leftovers)")
    ap.add_argument("--max-lines", type=int, default=0, help="print at most this many mismatch lines (0 = all)")
    args = ap.parse_args(argv)
    try:
        tol = DEFAULT_TOLERANCES.with_rules([_parse_tol(t) for t in args.tol], [_parse_ignore(i) for i in args.ignore])
        report = compare_bags(args.actual, args.expected, tol, args.topics, args.since_first)
    except (BagError, ValueError) as e:
        print(f"compare: error: {e}", file=sys.stderr)
        return 2
    lines = report.lines()
    shown = lines if args.max_lines <= 0 else lines[: args.max_lines]
    for line in shown:
        print(line)
    if len(shown) < len(lines):
        print(f"... {len(lines) - len(shown)} more mismatches", file=sys.stderr)
    print(report.summary(), file=sys.stderr)
    return 0 if report.equal else 1


if __name__ == "__main__":
    sys.exit(main())
