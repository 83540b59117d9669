"""Contacts between the hand's collision geometry and an object.

First contact, by concept: ``closure`` (results and statuses), ``sweep`` (a finger's motion and
the search's certificates), ``search`` (the one search loop, the solver and its cache),
``kernel`` (the compiled kernel's inputs). Contact queries: ``contact_query``; the hand's
collision shapes: ``hand_geometry``; nearest surface points: ``surface``.

The public first-contact names are importable from here; they load on first use, so that
``from handgrasp_ros.contacts.contact import Contact`` does not load the collision libraries.
"""

from __future__ import annotations

import importlib

_PUBLIC = {
    "closure": ("CONTACT", "GAP_TOL", "IN_COLLISION_AT_OPEN", "MODES", "NO_CONTACT", "PROXIMAL_FIRST",
                "FingerContactResult", "HandClosure"),
    "search": ("FirstContactSolver", "SOLVER_CACHE_SIZE", "close_hand", "first_contact", "solver_for"),
}
_WHERE = {name: module for module, names in _PUBLIC.items() for name in names}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value
