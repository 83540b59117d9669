"""Contacts <-> sensor_msgs/PointCloud2 (``/grasp/contacts``), packed with numpy.

One point per contact, little-endian, ``point_step`` 40 bytes, ``height`` 1, dense:

=========  ======  =======  ==========================================================
field      offset  type     meaning
=========  ======  =======  ==========================================================
x y z      0 4 8   float32  contact point on the object surface, m, frame ``palm``
normal_x   12      float32  unit inward normal (into the object), palm frame
normal_y   16      float32
normal_z   20      float32
finger     24      int32    finger index in thumb, index, middle, ring, pinky order
                            (0..4); :data:`PALM_FINGER_INDEX` (-1) for the palm
link       28      int32    index into ``HandKinematics.link_names`` (``palm`` = 0)
face       32      int32    object face (triangle) index, -1 when unknown
depth      36      float32  penetration depth, m (0 when touching)
=========  ======  =======  ==========================================================

(``sensor_msgs_py`` is not available as a wheel, hence this module.)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.hand.config import FINGER_NAMES

#: The ``finger`` value of a palm contact.
PALM_FINGER_INDEX = -1

CONTACT_DTYPE = np.dtype([
    ("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
    ("normal_x", "<f4"), ("normal_y", "<f4"), ("normal_z", "<f4"),
    ("finger", "<i4"), ("link", "<i4"), ("face", "<i4"), ("depth", "<f4"),
])

_DATATYPE = {"<f4": PointField.FLOAT32, "<i4": PointField.INT32}
_NUMPY = {PointField.FLOAT32: "<f4", PointField.INT32: "<i4", PointField.FLOAT64: "<f8",
          PointField.UINT32: "<u4", PointField.INT16: "<i2", PointField.UINT16: "<u2",
          PointField.INT8: "i1", PointField.UINT8: "u1"}


def finger_index(finger: str) -> int:
    """0..4 for thumb..pinky, :data:`PALM_FINGER_INDEX` for ``palm``."""
    return FINGER_NAMES.index(finger) if finger in FINGER_NAMES else PALM_FINGER_INDEX


def contacts_to_array(contacts: Sequence[Contact], link_names: Sequence[str]) -> np.ndarray:
    """A structured array (:data:`CONTACT_DTYPE`) of contacts; links indexed in ``link_names``."""
    a = np.zeros(len(contacts), dtype=CONTACT_DTYPE)
    index = {l: i for i, l in enumerate(link_names)}
    for i, c in enumerate(contacts):
        a[i] = (*c.point, *c.normal, finger_index(c.finger), index.get(c.link, -1), c.face, c.depth)
    return a


def array_to_cloud(a: np.ndarray, stamp=None, frame_id: str = "palm") -> PointCloud2:
    """Pack a :data:`CONTACT_DTYPE` array into a PointCloud2."""
    a = np.ascontiguousarray(a, dtype=CONTACT_DTYPE)
    msg = PointCloud2()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height = 1
    msg.width = len(a)
    msg.fields = [
        PointField(name=name, offset=CONTACT_DTYPE.fields[name][1],
                   datatype=_DATATYPE[CONTACT_DTYPE.fields[name][0].str], count=1)
        for name in CONTACT_DTYPE.names
    ]
    msg.is_bigendian = False
    msg.point_step = CONTACT_DTYPE.itemsize
    msg.row_step = msg.point_step * len(a)
    msg.data = a.tobytes()
    msg.is_dense = True
    return msg


def contacts_to_cloud(contacts: Sequence[Contact], link_names: Sequence[str], stamp=None,
                      frame_id: str = "palm") -> PointCloud2:
    """``/grasp/contacts`` message of a list of contacts."""
    return array_to_cloud(contacts_to_array(contacts, link_names), stamp, frame_id)


def cloud_to_array(msg: PointCloud2) -> np.ndarray:
    """The points of a PointCloud2 as a structured array with the message's own fields."""
    endian = ">" if msg.is_bigendian else "<"
    dtype = np.dtype({
        "names": [f.name for f in msg.fields],
        "formats": [endian + _NUMPY[f.datatype].lstrip("<") for f in msg.fields],
        "offsets": [f.offset for f in msg.fields],
        "itemsize": msg.point_step,
    })
    n = msg.width * msg.height
    return np.frombuffer(bytes(msg.data), dtype=dtype, count=n)


def cloud_to_contacts(msg: PointCloud2, link_names: Sequence[str]) -> list[Contact]:
    """Contacts back from a ``/grasp/contacts`` message (part is not transmitted: 0)."""
    a = cloud_to_array(msg)
    out = []
    for r in a:
        fi = int(r["finger"])
        li = int(r["link"])
        out.append(Contact(
            point=np.array([r["x"], r["y"], r["z"]], dtype=float),
            normal=np.array([r["normal_x"], r["normal_y"], r["normal_z"]], dtype=float),
            finger=FINGER_NAMES[fi] if 0 <= fi < len(FINGER_NAMES) else "palm",
            link=link_names[li] if 0 <= li < len(link_names) else "",
            face=int(r["face"]), depth=float(r["depth"]),
        ))
    return out


