"""Message classes from ROS type names (``std_msgs/msg/Float64``), imported on demand.

``rosidl_runtime_py`` is not among the wheels, so this is its ``get_message`` in a few lines.
"""

from __future__ import annotations

import importlib
from typing import Any


def message_class(msgtype: str) -> type[Any] | None:
    """The rclpy message class of ``pkg/msg/Name`` (or ``pkg/Name``), or None if not importable."""
    parts = msgtype.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or parts[1] != "msg" or not all(parts):
        return None
    try:
        module = importlib.import_module(f"{parts[0]}.msg")
    except ImportError:
        return None
    cls = getattr(module, parts[2], None)
    return cls if isinstance(cls, type) and hasattr(cls, "_TYPE_SUPPORT") else None


def qos_numbers(profile: Any) -> dict[str, int | bool]:
    """An rclpy ``QoSProfile`` as the keyword arguments of ``handgrasp_ros.bags.make_qos``."""
    return dict(
        history=int(profile.history), depth=int(profile.depth), reliability=int(profile.reliability),
        durability=int(profile.durability), deadline_ns=profile.deadline.nanoseconds,
        lifespan_ns=profile.lifespan.nanoseconds, liveliness=int(profile.liveliness),
        liveliness_lease_ns=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )
