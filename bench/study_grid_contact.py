"""Hwang 2025's grid method for first contact (benchmark baseline only; the core never imports it).

Hwang 2025's ``fingers[]`` / ``angleCombinationPossibilities[]`` (Wolfram notebook, "WCK
algorithm"): step the joint angles on a grid and accept the first pose at which

(i)  the fingertip segment (a line from the last joint to the tip, no thickness) crosses a
     face of the polyhedron, and
(ii) every other joint point of the finger (base, MCP..DIP) lies outside the solid.

Two sweeps, both on the same finger chains as the core (``seg_end = base + L (cos th, 0,
-sin th)`` with cumulative angles in each finger's frame, see :mod:`handgrasp_ros.hand.config`):

* :func:`study_grid_pairs`: the notebook's 2-D sweep: for each ``theta_1`` in ``[0, pi/2]``
  (step), ``theta_2 = theta_3`` from 0 up to ``2 pi / 3`` until (i) and (ii) hold; returns the
  accepted ``(theta_1, theta_2)`` pairs.
* :func:`grid_first_contact`: the same test along the cam path (``theta = (dtheta/ds) s``,
  ``theta_1`` on the grid), i.e. the problem the core's first contact solves, for comparison.

Faces are tested in numpy (Moller-Trumbore, vectorised over grid poses x triangles); the
inside test uses the face planes, so the solid must be convex (Hwang 2025's polyhedra are).
"""

from __future__ import annotations

import math

import numpy as np

from handgrasp_ros.objects.body import GraspObject


def _palm_triangles(obj: GraspObject) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    parts = obj.parts_in_palm()
    tri = np.concatenate([np.asarray(p.triangles) for p in parts])
    normals = np.concatenate([np.asarray(p.face_normals) for p in parts])
    offsets = np.einsum("ij,ij->i", normals, tri[:, 0])
    return tri, normals, offsets


def chain_points(finger, thetas: np.ndarray) -> np.ndarray:
    """Joint and tip points (G, n+1, 3), palm frame, of a finger for joint angles (G, n)."""
    th = np.cumsum(np.atleast_2d(thetas), axis=1)
    L = np.asarray(finger.link_lengths)
    steps = L[None, :, None] * np.stack([np.cos(th), np.zeros_like(th), -np.sin(th)], axis=2)
    local = np.concatenate([np.zeros((th.shape[0], 1, 3)), np.cumsum(steps, axis=1)], axis=1)
    return local @ finger.base_rotation().T + np.asarray(finger.base_xyz)


def segments_cross_faces(a: np.ndarray, b: np.ndarray, tri: np.ndarray, eps: float = 1e-12) -> np.ndarray:
    """(G,) True where segment a[g] -> b[g] crosses at least one triangle (Moller-Trumbore)."""
    d = (b - a)[:, None, :]  # (G,1,3)
    e1 = (tri[:, 1] - tri[:, 0])[None]  # (1,F,3)
    e2 = (tri[:, 2] - tri[:, 0])[None]
    h = np.cross(d, e2)
    det = np.einsum("gfk,gfk->gf", e1, h)
    ok = np.abs(det) > eps
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = a[:, None, :] - tri[None, :, 0]
    u = inv * np.einsum("gfk,gfk->gf", s, h)
    q = np.cross(s, e1)
    v = inv * np.einsum("gfk,gfk->gf", d, q)
    t = inv * np.einsum("gfk,gfk->gf", e2, q)
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
    return hit.any(axis=1)


def _inside(points: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(...) True where a point is inside the convex solid (all face planes)."""
    return np.all(points @ normals.T - offsets <= 0.0, axis=-1)


def _accept(finger, thetas: np.ndarray, tri, normals, offsets) -> np.ndarray:
    pts = chain_points(finger, thetas)
    crosses = segments_cross_faces(pts[:, -2], pts[:, -1], tri)
    others_out = ~np.any(_inside(pts[:, :-1], normals, offsets), axis=1)
    return crosses & others_out


def grid_first_contact(kin, obj: GraspObject, finger: str, step: float = 0.02,
                       theta1_max: float = math.pi / 2) -> float | None:
    """First fold s on the grid ``theta_1 = 0, step, ...`` (cam-coupled) accepted by Hwang 2025's
    test, or None. One vectorised pass over the whole grid."""
    fc = kin.config.finger(finger)
    ratios = fc.joint_per_fold
    theta1 = np.arange(0.0, theta1_max + 1e-12, step)
    thetas = theta1[:, None] * (ratios / ratios[0])[None, :]
    ok = _accept(fc, thetas, *_palm_triangles(obj))
    idx = np.flatnonzero(ok)
    return float(theta1[idx[0]] / ratios[0]) if len(idx) else None


def study_grid_pairs(kin, obj: GraspObject, finger: str, step: float = 0.02,
                     theta2_max: float = 2 * math.pi / 3) -> list[tuple[float, float]]:
    """The notebook's sweep for one finger: accepted (theta_1, theta_2) pairs, theta_3 = theta_2."""
    fc = kin.config.finger(finger)
    geo = _palm_triangles(obj)
    theta1 = np.arange(0.0, math.pi / 2 + 1e-12, step)
    theta2 = np.arange(0.0, theta2_max + 1e-12, step)
    out = []
    n = fc.n_joints
    for a1 in theta1:
        th = np.zeros((len(theta2), n))
        th[:, 0] = a1
        th[:, 1:] = theta2[:, None]
        ok = np.flatnonzero(_accept(fc, th, *geo))
        if len(ok):
            out.append((float(a1), float(theta2[ok[0]])))
    return out
