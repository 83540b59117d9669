"""The wrench each finger (and the palm) applies to the object, about its centroid.

``w_i = sum_{c on i} [f_c; (p_c - centroid) x f_c]`` (palm frame, N and N m); their sum
over the fingers and the palm balances the external wrench: ``sum_i w_i = -w_ext``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from handgrasp_ros.contacts.contact import Contact


def finger_wrenches(contacts: Sequence[Contact], forces: Sequence[np.ndarray], centroid: np.ndarray,
                    torsions: Sequence[float] | None = None) -> dict[str, np.ndarray]:
    """(6,) wrench [force; torque about ``centroid``] per finger (or ``palm``) from contact forces.

    ``torsions`` are soft-finger moments about each contact's normal (N m), when present.
    """
    out: dict[str, np.ndarray] = {}
    c0 = np.asarray(centroid, dtype=float)
    for k, (contact, f) in enumerate(zip(contacts, forces)):
        f = np.asarray(f, dtype=float)
        tau = np.cross(np.asarray(contact.point, dtype=float) - c0, f)
        if torsions is not None:
            tau = tau + torsions[k] * np.asarray(contact.normal, dtype=float)
        w = out.setdefault(contact.finger, np.zeros(6))
        w[:3] += f
        w[3:] += tau
    return out
