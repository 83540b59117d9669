"""First contact's results and statuses: what a finger closing on an object found.

A finger closes along its cam path (fold ``s``, ``theta = (dtheta/ds) s``) until a link comes
within :data:`GAP_TOL` of the object (:mod:`handgrasp_ros.contacts.search` finds where). Its
:class:`FingerContactResult` has one status:

* ``contact``: a link touches and the mode accepts it;
* ``proximal_first``: mode ``tip_first`` (Hwang 2025's rule: only the distal link touching first
  counts) and a proximal link touched first; the finger still stops there;
* ``no_contact``: nothing touches up to ``s_max``;
* ``in_collision_at_open``: a link already overlaps the object at ``s = 0`` deeper than the gap
  tolerance (that finger only).

:class:`HandClosure` holds every finger's result and the palm's contacts, and answers what the
hand looks like at a commanded fold (each finger stops at its first contact).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from handgrasp_ros.contacts.contact import Contact

#: First-contact modes: ``any_link`` accepts whichever link touches first; ``tip_first``
#: (Hwang 2025) only the distal link.
MODES = ("any_link", "tip_first")

#: Statuses of a finger's result.
CONTACT = "contact"
PROXIMAL_FIRST = "proximal_first"
NO_CONTACT = "no_contact"
IN_COLLISION_AT_OPEN = "in_collision_at_open"

#: A link this close to the object (m) touches it.
GAP_TOL = 1e-5


@dataclass(frozen=True)
class FingerContactResult:
    """Where one finger first touches the object.

    Attributes:
        finger: finger name.
        status: ``contact``, ``proximal_first`` (tip_first mode: a proximal link touched
            first; the finger still stops there), ``no_contact`` or ``in_collision_at_open``.
        s_contact: fold at first contact (None for ``no_contact`` / ``in_collision_at_open``).
        angles: the finger's joint angles at ``s_contact`` (rad, MCP first; at ``s_max`` when
            it never touches, at 0 when in collision at open).
        contacts: the finger's contacts there (palm frame).
        first_link: the link that touched (or overlaps) first, else None.
        evaluations: fcl distance evaluations spent.
        message: a human-readable explanation.
    """

    finger: str
    status: str
    s_contact: float | None
    angles: np.ndarray
    contacts: tuple[Contact, ...] = ()
    first_link: str | None = None
    evaluations: int = 0
    message: str = ""

    @property
    def accepted(self) -> bool:
        """True when the finger touches and the mode accepts it."""
        return self.status == CONTACT

    @property
    def s_stop(self) -> float | None:
        """The fold where the finger physically stops (None: it never touches)."""
        if self.status == IN_COLLISION_AT_OPEN:
            return 0.0
        return self.s_contact


@dataclass(frozen=True)
class HandClosure:
    """All fingers closed on one object.

    Attributes:
        results: finger -> its :class:`FingerContactResult` (finger order).
        palm_contacts: contacts of the palm with the object (the palm does not move).
        mode: ``any_link`` or ``tip_first``.
        s_max: the largest fold searched.
    """

    results: dict[str, FingerContactResult]
    palm_contacts: tuple[Contact, ...]
    mode: str
    s_max: float
    _kin: object = field(repr=False, compare=False, default=None)

    def folds(self, s: float | Mapping[str, float]) -> dict[str, float]:
        """Stopped fold per finger for a commanded fold: ``s_i = min(s, s_contact_i)``.

        ``s`` is one fold or a fold per finger. A finger in collision at open stays at 0.
        """
        out = {}
        for f, r in self.results.items():
            cmd = float(s[f]) if isinstance(s, Mapping) else float(s)
            stop = r.s_stop
            out[f] = cmd if stop is None else min(cmd, stop)
        return out

    def joint_angles(self, s: float | Mapping[str, float]) -> np.ndarray:
        """Joint angles (rad, suite order) of the hand stopped on the object at commanded fold s."""
        return self._kin.angles_from_folds(self.folds(s))  # type: ignore[union-attr]

    @property
    def contacts(self) -> list[Contact]:
        """Contacts of the accepted fingers and the palm, at full closure."""
        out = list(self.palm_contacts)
        for r in self.results.values():
            if r.accepted:
                out += r.contacts
        return out

    @property
    def all_contacts(self) -> list[Contact]:
        """Every contact found, including rejected (``proximal_first``) and overlapping fingers."""
        out = list(self.palm_contacts)
        for r in self.results.values():
            out += r.contacts
        return out

    def contacts_at(self, s: float | Mapping[str, float]) -> list[Contact]:
        """Contacts present at commanded fold s: the palm's and those of accepted fingers
        whose commanded fold has reached their contact fold."""
        out = list(self.palm_contacts)
        for f, r in self.results.items():
            cmd = float(s[f]) if isinstance(s, Mapping) else float(s)
            if r.accepted and r.s_contact is not None and cmd >= r.s_contact:
                out += r.contacts
        return out
