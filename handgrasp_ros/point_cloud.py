"""The PointCloud2 layout in numpy, without ROS: the one decoder of a cloud's field table and
the ``/grasp/contacts`` point layout (:data:`CONTACT_DTYPE`).

Shared by the node side (:mod:`handgrasp_ros.ros.contact_cloud`, :mod:`handgrasp_ros.ros.output_check`)
and the bag comparer (:mod:`handgrasp_ros.bags.compare`, which reads rosbags' messages and never
imports ROS), so a cloud is packed and unpacked by one table.

``sensor_msgs/PointField`` datatype codes (REP: ``sensor_msgs/msg/PointField``): 1 INT8, 2 UINT8,
3 INT16, 4 UINT16, 5 INT32, 6 UINT32, 7 FLOAT32, 8 FLOAT64.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 = range(1, 9)

#: PointField datatype -> numpy type code (byte order added by :func:`field_dtype`).
POINT_FIELD_TYPES: dict[int, str] = {INT8: "i1", UINT8: "u1", INT16: "i2", UINT16: "u2",
                                     INT32: "i4", UINT32: "u4", FLOAT32: "f4", FLOAT64: "f8"}
#: The float datatypes (checked for NaN / inf before a cloud is published).
FLOAT_TYPES = (FLOAT32, FLOAT64)

#: The fields every ``/grasp/contacts`` point has, little-endian, 40 bytes (table in
#: :mod:`handgrasp_ros.ros.contact_cloud`): the layout of a cloud that names no object revision.
CONTACT_CORE_DTYPE = np.dtype([
    ("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
    ("normal_x", "<f4"), ("normal_y", "<f4"), ("normal_z", "<f4"),
    ("finger", "<i4"), ("link", "<i4"), ("face", "<i4"), ("depth", "<f4"),
])
#: The field naming the object revision a contact was computed for (its low 32 bits).
REVISION_FIELD = "object_revision"
#: One ``/grasp/contacts`` point as contact_node publishes it, 44 bytes: the core fields and
#: :data:`REVISION_FIELD`.
CONTACT_DTYPE = np.dtype(CONTACT_CORE_DTYPE.descr + [(REVISION_FIELD, "<u4")])


def wire_revision(revision: int) -> int:
    """The :data:`REVISION_FIELD` value of an object revision (its low 32 bits)."""
    return int(revision) & 0xFFFFFFFF


def revisions_ahead(wire: int, revision: int) -> int:
    """How many revisions the cloud's ``wire`` revision is ahead of ``revision`` (negative:
    behind), compared modulo 2**32 as the field holds them (a follower's unconfirmed -1 is one
    behind the owner's 0)."""
    d = (int(wire) - wire_revision(revision)) & 0xFFFFFFFF
    return d - (1 << 32) if d >= 1 << 31 else d


def field_dtype(datatype: int, big_endian: bool = False) -> np.dtype:
    """The numpy type of one PointField datatype; :class:`ValueError` for an unknown code."""
    code = POINT_FIELD_TYPES.get(int(datatype))
    if code is None:
        raise ValueError(f"unknown PointField datatype {datatype}")
    return np.dtype((">" if big_endian else "<") + code)


def datatype_of(dt: np.dtype) -> int:
    """The PointField datatype code of a numpy scalar type (inverse of :func:`field_dtype`)."""
    code = dt.str[1:]
    for k, v in POINT_FIELD_TYPES.items():
        if v == code:
            return k
    raise ValueError(f"no PointField datatype for numpy type {dt}")


def layout_fields(dtype: np.dtype = CONTACT_DTYPE) -> list[tuple[str, int, int]]:
    """(name, offset, datatype) of every field of a structured point dtype, in order."""
    return [(name, dtype.fields[name][1], datatype_of(dtype.fields[name][0])) for name in dtype.names]


def cloud_dtype(fields: Sequence[tuple[str, int, int]], point_step: int, big_endian: bool = False) -> np.dtype:
    """The structured dtype of a cloud's field table ``(name, offset, datatype)`` and ``point_step``.

    Raises :class:`ValueError` for an unknown datatype or fields that overlap / do not fit."""
    return np.dtype({"names": [f[0] for f in fields],
                     "formats": [field_dtype(f[2], big_endian) for f in fields],
                     "offsets": [int(f[1]) for f in fields], "itemsize": int(point_step)})
