"""Message definitions and type hashes (RIHS01) for bag connections, from rosbags' Jazzy typestore.

A type the typestore lacks is looked up as a ``.msg`` file under ``share/<pkg>/msg/`` of every
prefix in ``AMENT_PREFIX_PATH`` (where colcon and the wheels install interface files).
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from handgrasp_ros.exceptions import BagError


@lru_cache(maxsize=1)
def typestore() -> Typestore:
    """The ROS 2 Jazzy typestore (one per process; extended in place with found .msg files)."""
    return get_typestore(Stores.ROS2_JAZZY)


def _msg_file(msgtype: str) -> Path | None:
    pkg, _, name = msgtype.split("/") if msgtype.count("/") == 2 else (None, None, None)
    if not pkg:
        return None
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        path = Path(prefix) / "share" / pkg / "msg" / f"{name}.msg"
        if path.is_file():
            return path
    return None


def _register_from_msg_files(store: Typestore, msgtype: str, depth: int = 0) -> bool:
    path = _msg_file(msgtype)
    if path is None or depth > 20:
        return False
    types = get_types_from_msg(path.read_text(), msgtype)
    try:
        store.register(types)
    except Exception:  # a nested type is unknown: find it too, then retry
        return False
    return True


def message_definition(msgtype: str) -> tuple[str, str]:
    """``(msgdef, rihs01)`` of a ROS 2 type such as ``sensor_msgs/msg/JointState``.

    Raises ``BagError`` naming the type when neither the typestore nor a .msg file knows it.
    """
    store = typestore()
    if msgtype not in store.fielddefs:
        _register_from_msg_files(store, msgtype)
    try:
        msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
        return msgdef, store.hash_rihs01(msgtype)
    except Exception as e:  # rosbags raises KeyError / TypesysError for unknown types
        raise BagError(f"unknown message type {msgtype}: no definition in the Jazzy typestore or AMENT_PREFIX_PATH ({e})") from None
