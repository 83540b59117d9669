"""Offered QoS profiles as rosbag2 stores them (``rosbags.interfaces.Qos``), built without rclpy.

The policy numbers are the rmw enum values, which rclpy's ``*Policy`` enums and rosbags'
``Qos*`` enums share, so a node converts an rclpy ``QoSProfile`` by passing its ``.value``s.
"""

from __future__ import annotations

from collections.abc import Sequence

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

_NS = 1_000_000_000
#: rmw's "infinite" duration as rosbag2 writes it in metadata (0 sec 0 nsec = default/unset).
_UNSET = QosTime(0, 0)


def _time(ns: int) -> QosTime:
    if ns <= 0 or ns >= 2**63 - 1:
        return _UNSET
    return QosTime(ns // _NS, ns % _NS)


def make_qos(
    *,
    history: int = QosHistory.KEEP_LAST.value,
    depth: int = 100,
    reliability: int = QosReliability.RELIABLE.value,
    durability: int = QosDurability.VOLATILE.value,
    deadline_ns: int = 0,
    lifespan_ns: int = 0,
    liveliness: int = QosLiveliness.AUTOMATIC.value,
    liveliness_lease_ns: int = 0,
    avoid_ros_namespace_conventions: bool = False,
) -> Qos:
    """A rosbags ``Qos`` from rmw policy numbers and durations in ns (<= 0 or max = unset)."""
    return Qos(
        history=QosHistory(int(history)),
        depth=int(depth),
        reliability=QosReliability(int(reliability)),
        durability=QosDurability(int(durability)),
        deadline=_time(int(deadline_ns)),
        lifespan=_time(int(lifespan_ns)),
        liveliness=QosLiveliness(int(liveliness)),
        liveliness_lease_duration=_time(int(liveliness_lease_ns)),
        avoid_ros_namespace_conventions=bool(avoid_ros_namespace_conventions),
    )


def default_qos(latched: bool = False) -> Qos:
    """The suite's profiles (nodes/qos.py): reliable keep-last 100, or transient-local depth 1."""
    if latched:
        return make_qos(depth=1, durability=QosDurability.TRANSIENT_LOCAL.value)
    return make_qos()


def is_latched(profiles: Sequence[Qos]) -> bool:
    """True when any offered profile is transient local (a player should latch that topic)."""
    return any(q.durability == QosDurability.TRANSIENT_LOCAL for q in profiles)
