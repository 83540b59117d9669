"""One point contact between a hand link and an object, in the palm frame."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Contact:
    """A point contact.

    Attributes:
        point: contact point on the object surface, palm frame, m, shape (3,).
        normal: unit inward surface normal (pointing into the object, i.e. the
            direction in which the finger pushes), palm frame, shape (3,).
        finger: finger name (``thumb``, ``index``, ``middle``, ``ring``, ``pinky``)
            or ``palm``.
        link: URDF link name that touches (e.g. ``index_distal``, ``palm``).
        face: index of the object face touched (-1 when not a mesh face, e.g. on an analytic
            sphere, capsule or cylinder); at an edge or a vertex, the lowest-numbered of the
            faces meeting there.
        depth: penetration depth, m (>= 0; 0 for a touching contact).
        part: index of the object's collision part touched.
        feature: what was touched: ``face``, ``edge`` or ``vertex``. At a face the normal is
            the face's; at an edge or a vertex it is the link's surface normal there (the
            direction between the link's and the object's nearest points, e.g. a capsule's
            ``(p_object - p_axis) / |p_object - p_axis|``), except for a link overlapping the
            object (then the mean of the adjacent faces' normals).
    """

    point: np.ndarray
    normal: np.ndarray
    finger: str
    link: str
    face: int = -1
    depth: float = 0.0
    part: int = 0
    feature: str = field(default="face")
