"""Contacts <-> sensor_msgs/PointCloud2 (``/grasp/contacts``), packed with numpy.

One point per contact, little-endian, ``point_step`` 44 bytes, ``height`` 1, dense:

===============  ======  =======  ====================================================
field            offset  type     meaning
===============  ======  =======  ====================================================
x y z            0 4 8   float32  contact point on the object surface, m, frame ``palm``
normal_x         12      float32  unit inward normal (into the object), palm frame
normal_y         16      float32
normal_z         20      float32
finger           24      int32    finger index in thumb, index, middle, ring, pinky
                                  order (0..4); :data:`PALM_FINGER_INDEX` (-1) for the palm
link             28      int32    index into ``HandKinematics.link_names`` (``palm`` = 0)
face             32      int32    object face (triangle) index, -1 when unknown
depth            36      float32  penetration depth, m (0 when touching)
object_revision  40      uint32   the object revision the contact was computed for (low
                                  32 bits of contact_node's ``object_revision`` parameter)
===============  ======  =======  ====================================================

``object_revision`` is what lets grasp_node tell a contact set computed for the previous object,
still in flight when the object changed, from one of the current object (issue 29): while it
follows an owner (``object_source``) it skips the first (counted) and waits for the owner's new
object on the second. A cloud from another
publisher may leave the field out (the 40 bytes before it, :data:`CONTACT_CORE_DTYPE`); such a
cloud, like an empty one, names no revision and is analysed with the object the node has.

A received cloud is checked before anything is built from it (:func:`cloud_to_array`,
:func:`cloud_to_contacts`; bounds in :mod:`~handgrasp_ros.ros.input_limits`): at most
:data:`MAX_CONTACTS` points, every field above present with its datatype (no unknown
datatype), ``data`` as long as ``width * height * point_step``, one ``object_revision`` for
every point when the field is there; per point: finite
coordinates within the workspace, a unit normal, ``finger`` in -1..4, ``link`` an index of
the URDF's links, a finite depth in [0, :data:`MAX_CONTACT_DEPTH_M`]. Anything else raises
:class:`~handgrasp_ros.exceptions.GraspInputError` naming the field and the point.

(``sensor_msgs_py`` is not available as a wheel, hence this module.) The layout itself,
:data:`~handgrasp_ros.point_cloud.CONTACT_DTYPE`, and the field-table decoder are in
:mod:`handgrasp_ros.point_cloud`, shared with the bag comparer.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.exceptions import GraspInputError
from handgrasp_ros.hand.config import FINGER_NAMES
from handgrasp_ros.point_cloud import (
    CONTACT_CORE_DTYPE,
    CONTACT_DTYPE,
    POINT_FIELD_TYPES,
    REVISION_FIELD,
    cloud_dtype,
    field_dtype,
    layout_fields,
    wire_revision,
)
from handgrasp_ros.ros.input_limits import MAX_CONTACT_DEPTH_M, MAX_CONTACTS, WORKSPACE_RADIUS_M

#: The ``finger`` value of a palm contact.
PALM_FINGER_INDEX = -1


def finger_index(finger: str) -> int:
    """0..4 for thumb..pinky, :data:`PALM_FINGER_INDEX` for ``palm``."""
    return FINGER_NAMES.index(finger) if finger in FINGER_NAMES else PALM_FINGER_INDEX


def contacts_to_array(contacts: Sequence[Contact], link_names: Sequence[str],
                      object_revision: int | None = None) -> np.ndarray:
    """A structured array of contacts; links indexed in ``link_names``: :data:`CONTACT_DTYPE`
    with every point naming ``object_revision``, or :data:`CONTACT_CORE_DTYPE` when it is None."""
    dtype = CONTACT_CORE_DTYPE if object_revision is None else CONTACT_DTYPE
    a = np.zeros(len(contacts), dtype=dtype)
    index = {l: i for i, l in enumerate(link_names)}
    for i, c in enumerate(contacts):
        core = (*c.point, *c.normal, finger_index(c.finger), index.get(c.link, -1), c.face, c.depth)
        a[i] = core if object_revision is None else (*core, wire_revision(object_revision))
    return a


def array_to_cloud(a: np.ndarray, stamp=None, frame_id: str = "palm") -> PointCloud2:
    """Pack a :data:`CONTACT_DTYPE` or :data:`CONTACT_CORE_DTYPE` array into a PointCloud2."""
    if a.dtype not in (CONTACT_DTYPE, CONTACT_CORE_DTYPE):
        raise ValueError(f"a contact array has the dtype CONTACT_DTYPE or CONTACT_CORE_DTYPE, got {a.dtype}")
    a = np.ascontiguousarray(a)
    msg = PointCloud2()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height = 1
    msg.width = len(a)
    msg.fields = [PointField(name=name, offset=offset, datatype=datatype, count=1)
                  for name, offset, datatype in layout_fields(a.dtype)]
    msg.is_bigendian = False
    msg.point_step = a.dtype.itemsize
    msg.row_step = msg.point_step * len(a)
    msg.data = a.tobytes()
    msg.is_dense = True
    return msg


def contacts_to_cloud(contacts: Sequence[Contact], link_names: Sequence[str], stamp=None,
                      frame_id: str = "palm", object_revision: int | None = None) -> PointCloud2:
    """``/grasp/contacts`` message of a list of contacts (naming ``object_revision`` unless None)."""
    return array_to_cloud(contacts_to_array(contacts, link_names, object_revision), stamp, frame_id)


def cloud_to_array(msg: PointCloud2, max_points: int = MAX_CONTACTS) -> np.ndarray:
    """The points of a PointCloud2 as a structured array with the message's own fields.

    Raises :class:`GraspInputError` for more than ``max_points`` points (checked before the
    data is read), an unknown field datatype, a field that does not fit ``point_step``, or
    ``data`` shorter than the points it declares.
    """
    n = int(msg.width) * int(msg.height)
    if n > max_points:
        raise GraspInputError(f"contact cloud of {n} points: more than the {max_points} a hand can have "
                              f"(bound MAX_CONTACTS)")
    step = int(msg.point_step)
    names = []
    for f in msg.fields:
        if f.datatype not in POINT_FIELD_TYPES:
            raise GraspInputError(f"contact cloud field {f.name!r}: unknown PointField datatype {f.datatype}")
        if f.count != 1:
            raise GraspInputError(f"contact cloud field {f.name!r}: count {f.count}, expected 1")
        fmt = field_dtype(f.datatype, bool(msg.is_bigendian))
        if f.offset + fmt.itemsize > step:
            raise GraspInputError(f"contact cloud field {f.name!r} at offset {f.offset} does not fit "
                                  f"point_step {step}")
        if f.name in names:
            raise GraspInputError(f"contact cloud field {f.name!r} given twice")
        names.append(f.name)
    if n and len(msg.data) < n * step:
        raise GraspInputError(f"contact cloud data holds {len(msg.data)} bytes, {n} points of "
                              f"{step} bytes need {n * step}")
    try:
        dtype = cloud_dtype([(f.name, f.offset, f.datatype) for f in msg.fields], step, bool(msg.is_bigendian))
    except (ValueError, TypeError) as e:
        raise GraspInputError(f"contact cloud fields overlap: {e}") from None
    if n == 0:
        return np.zeros(0, dtype=dtype)
    return np.frombuffer(bytes(msg.data[:n * step]), dtype=dtype, count=n)


def check_contact_array(a: np.ndarray, n_links: int) -> None:
    """Raise :class:`GraspInputError` unless every point of ``a`` is a contact the hand can have.

    ``a`` has the fields of :data:`CONTACT_CORE_DTYPE` (by name, any datatype) and may have
    ``object_revision`` (an integer, the same on every point); ``n_links`` is the number of URDF
    links (``link`` indexes ``HandKinematics.link_names``).
    """
    names = a.dtype.names or ()
    for name in CONTACT_DTYPE.names:
        if name not in names:
            if name == REVISION_FIELD:
                continue
            raise GraspInputError(f"contact cloud has no field {name!r}")
        if name in ("finger", "link", "face", REVISION_FIELD):
            if a.dtype[name].kind not in "iu":
                raise GraspInputError(f"contact cloud field {name!r} must be an integer type, got {a.dtype[name]}")
        elif a.dtype[name].kind != "f":
            raise GraspInputError(f"contact cloud field {name!r} must be a float type, got {a.dtype[name]}")
    if len(a) == 0:
        return

    def bad(mask: np.ndarray, what: str) -> None:
        if np.any(mask):
            i = int(np.flatnonzero(mask)[0])
            raise GraspInputError(f"contact cloud point {i}: {what} ({int(mask.sum())} of {len(a)} points)")

    P = np.stack([a["x"], a["y"], a["z"]], axis=1).astype(float)
    N = np.stack([a["normal_x"], a["normal_y"], a["normal_z"]], axis=1).astype(float)
    bad(~np.all(np.isfinite(P), axis=1), "point not finite")
    bad(np.linalg.norm(P, axis=1) > WORKSPACE_RADIUS_M,
        f"point farther than {WORKSPACE_RADIUS_M} m from the palm (bound WORKSPACE_RADIUS_M)")
    bad(~np.all(np.isfinite(N), axis=1), "normal not finite")
    bad(np.abs(np.linalg.norm(N, axis=1) - 1.0) > 1e-3, "normal is not a unit vector")
    finger = a["finger"].astype(np.int64)
    wrong = (finger < PALM_FINGER_INDEX) | (finger >= len(FINGER_NAMES))
    if np.any(wrong):
        bad(wrong, f"finger {int(finger[wrong][0])} not in {PALM_FINGER_INDEX}..{len(FINGER_NAMES) - 1}")
    link = a["link"].astype(np.int64)
    wrong = (link < 0) | (link >= n_links)
    if np.any(wrong):
        bad(wrong, f"link {int(link[wrong][0])} not a URDF link index (0..{n_links - 1})")
    depth = a["depth"].astype(float)
    bad(~np.isfinite(depth) | (depth < 0.0) | (depth > MAX_CONTACT_DEPTH_M),
        f"depth not finite or outside [0, {MAX_CONTACT_DEPTH_M}] m (bound MAX_CONTACT_DEPTH_M)")
    if REVISION_FIELD in names:
        revision = a[REVISION_FIELD].astype(np.int64)
        bad(revision != revision[0], f"{REVISION_FIELD} differs from point 0's {int(revision[0])}: a contact "
                                     f"set is computed for one object")


@dataclasses.dataclass(frozen=True)
class ContactCloud:
    """A checked ``/grasp/contacts`` message: its contacts, and the object revision they were
    computed for (the field's 32 bits; None: the cloud names none, e.g. it has no point)."""

    contacts: list[Contact]
    object_revision: int | None


def read_contact_cloud(msg: PointCloud2, link_names: Sequence[str]) -> ContactCloud:
    """The contacts and object revision of a ``/grasp/contacts`` message (part is not
    transmitted: 0).

    Raises :class:`GraspInputError` for a cloud that is not one (see the module doc)."""
    a = cloud_to_array(msg)
    check_contact_array(a, len(link_names))
    revision = int(a[REVISION_FIELD][0]) if len(a) and REVISION_FIELD in a.dtype.names else None
    return ContactCloud(_contacts(a, link_names), revision)


def cloud_to_contacts(msg: PointCloud2, link_names: Sequence[str]) -> list[Contact]:
    """Contacts back from a ``/grasp/contacts`` message (see :func:`read_contact_cloud`)."""
    return read_contact_cloud(msg, link_names).contacts


def _contacts(a: np.ndarray, link_names: Sequence[str]) -> list[Contact]:
    out = []
    for r in a:
        fi = int(r["finger"])
        out.append(Contact(
            point=np.array([r["x"], r["y"], r["z"]], dtype=float),
            normal=np.array([r["normal_x"], r["normal_y"], r["normal_z"]], dtype=float),
            finger=FINGER_NAMES[fi] if fi != PALM_FINGER_INDEX else "palm",
            link=link_names[int(r["link"])],
            face=int(r["face"]), depth=float(r["depth"]),
        ))
    return out
