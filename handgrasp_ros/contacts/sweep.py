"""The sweep of a finger closing along its cam path, and the certificates of the first-contact search.

A finger's joints follow its fold ``s``: ``theta = (dtheta/ds) s``. The search
(:mod:`handgrasp_ros.contacts.search`) advances ``s`` by steps that are each a proof that the
interval crossed is clear; this module holds the finger's motion and those proofs:

* **Lipschitz speed**: a point of link ``j`` moves, per unit fold, at most
  ``V_j = sum_{k <= j} |dtheta_k/ds| (sum_{m=k}^{j-1} l_m + reach_j)`` (``l_m``: distance from
  joint ``m`` to joint ``m+1``; ``reach_j``: farthest point of link ``j``'s collision shapes from
  its joint), so with distance ``d_j`` at fold ``s`` the link cannot touch before
  ``s + (d_j - gap_tol/2) / V_j`` (:attr:`FingerSweep.speed`).
* **Second order** (:meth:`FingerSweep.slab_step`), for a link that is one capsule on a revolute
  chain: with ``n`` the unit direction from the link's witness point to the object's, the object
  lies in ``n . x >= c`` (``c``: its support, exact from coal's witness for one convex part,
  else the minimum over its vertices) and the capsule in ``n . x <= max_i n . e_i(s) + r`` (axis
  ends ``e_i``), so ``d >= c - r - max_i n . e_i(s)``; with ``A_i`` a bound of
  ``|d^2 e_i / ds^2|`` from the joint rates and lever arms (:func:`capsule_bounds`),
  ``n . e_i(s + t) <= n . e_i + (n . de_i/ds) t + A_i t^2 / 2``, and the step ends where this
  lower bound reaches ``gap_tol / 2``. Near a face contact it is a Newton step with a certified
  second-order correction, so the advancement converges quadratically instead of geometrically
  (ratio ``1 - u/V``).
* **Broad phase** (:meth:`FingerSweep.sweep_misses`): a link whose whole sweep over
  ``[s0, s1]`` (its bounding sphere at the middle fold, grown by ``V_j (s1 - s0) / 2``) misses
  every part's bounding sphere is never measured.

Two kinematics move the links, with the same methods, so the search has one loop:

* :class:`FingerSweep`: the tree's general chain (quaternions,
  :func:`~handgrasp_ros.hand.chain.chain_poses`), for any finger;
* :class:`PlanarSweep`: the finger's :class:`~handgrasp_ros.hand.chain.PlanarChain` (every joint
  about one axis, as in the suite's hands): one sin/cos per link with precomputed per-link
  vectors, in plain floats, coal transforms updated in place; its second-order step also uses a
  sharper, direction-aware acceleration bound (``|n_perp| sum_m cum_m^2 |x_m perp|``). The
  general sweep stays the reference the tests check it against.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from handgrasp_ros.contacts.contact_query import ContactScene, _bounding_sphere
from handgrasp_ros.contacts.hand_geometry import HandGeometry
from handgrasp_ros.hand.chain import JointInfo, PlanarChain, chain_poses
from handgrasp_ros.spatial import Quat, Vec, quat_rotate


def capsule_bounds(hand: HandGeometry, links: Sequence[str], joints: Sequence[JointInfo], ratios: Sequence[float],
                   lengths: Sequence[float]) -> list:
    """Per link made of one capsule (and a revolute chain): its radius, its axis ends in the
    link frame, and per end ``A = sum_k |r_k| (2 S_k L_k + sum_{m >= k} |r_m| L_m)``, a bound of
    the end's acceleration per unit fold^2 (``r_k = dtheta_k/ds``, ``S_k = sum_{m < k} |r_m|``,
    ``L_k`` the chain length from joint ``k`` to the end); None for other links. From
    ``de/ds = sum_k r_k w_k x (e - o_k)``: ``|dw_k/ds| <= S_k`` and
    ``|d(e - o_k)/ds| <= S_k L_k + sum_{m >= k} |r_m| L_m``."""
    out = []
    a = [abs(float(r)) for r in ratios]
    revolute = all(j.kind in ("revolute", "continuous") for j in joints)
    for jl, link in enumerate(links):
        cap = hand.tree.capsule(link)
        if not revolute or cap is None:
            out.append(None)
            continue
        radius, ends = cap
        accel = []
        for e in ends:
            le = math.sqrt(sum(c * c for c in e))
            L = [sum(lengths[k:jl]) + le for k in range(jl + 1)]
            A = 0.0
            for k in range(jl + 1):
                S = sum(a[:k])
                A += a[k] * (2.0 * S * L[k] + sum(a[m] * L[m] for m in range(k, jl + 1)))
            accel.append(A)
        out.append((radius, tuple(ends), tuple(accel)))
    return out


def lever_arms(hand: HandGeometry, links: Sequence[str]) -> list[list[float]]:
    """``L[k][j]`` (``k <= j``, else 0): a bound of the distance from joint ``k`` of a chain of
    ``links`` (proximal first) to any point of link ``j``'s collision shapes, m: the distances
    joint to joint from ``k`` to ``j`` plus link ``j``'s reach. A point of link ``j`` moves at most
    ``sum_k |dtheta_k| L[k][j]`` (the Lipschitz bound of the module doc)."""
    joints = [hand.joints[l] for l in links]
    lengths = [math.sqrt(sum(c * c for c in j.p)) for j in joints[1:]]
    return [[sum(lengths[k:j]) + hand.reach(links[j]) if k <= j else 0.0 for j in range(len(links))]
            for k in range(len(links))]


class FingerSweep:
    """One finger closing along its cam path, on the tree's general chain.

    Args:
        hand: the hand's collision geometry (and its tree).
        name: the finger.
        links: its links, proximal first.
        ratios: ``dtheta_k/ds`` per joint, rad per unit fold.

    Attributes:
        speed: ``V_j`` per link, m per unit fold (the Lipschitz bound).
        capsules: per link ``(radius, axis ends (link frame), A per end)`` or None
            (:func:`capsule_bounds`).
    """

    def __init__(self, hand: HandGeometry, name: str, links: Sequence[str], ratios: Sequence[float]) -> None:
        self.name = name
        self.links = tuple(links)
        self.joints = [hand.joints[l] for l in links]
        self.ratios = np.asarray(ratios, dtype=float)
        self.base_p, self.base_q = hand.link_pose(self.joints[0].parent, {})
        self.rates = [float(r) for r in self.ratios]
        lengths = [math.sqrt(sum(c * c for c in j.p)) for j in self.joints[1:]]
        L = lever_arms(hand, self.links)
        self.speed: list[float] = [float(sum(abs(self.ratios[k]) * L[k][jl] for k in range(jl + 1)))
                                   for jl in range(len(self.joints))]
        self.capsules = capsule_bounds(hand, self.links, self.joints, self.ratios, lengths)

    # ---------------------------------------------------------------- kinematics
    def poses(self, s: float, upto: int) -> list[tuple[Vec, Quat]]:
        """Poses palm <- link of links ``0..upto`` at fold ``s``."""
        return chain_poses(self.base_p, self.base_q, self.joints[: upto + 1], [r * s for r in self.rates[: upto + 1]])

    def place(self, scene: ContactScene, s: float, j: int) -> list[tuple[Vec, Quat]]:
        """Place link ``j`` at fold ``s``; returns what :meth:`slab_step` needs (the poses 0..j)."""
        poses = self.poses(s, j)
        scene.place_link(self.links[j], *poses[j])
        return poses

    def place_finger(self, scene: ContactScene, s: float) -> None:
        """Place every link of the finger at fold ``s``."""
        for link, (p, q) in zip(self.links, self.poses(s, len(self.links) - 1)):
            scene.place_link(link, p, q)

    def _centre_at(self, lo, s: float, j: int) -> Vec:
        """Link ``j``'s bounding-sphere centre (palm frame, m) at fold ``s``."""
        p, q = self.poses(s, j)[j]
        c = quat_rotate(q, lo.centre)
        return p[0] + c[0], p[1] + c[1], p[2] + c[2]

    def _end_motion(self, j: int, poses, nx: float, ny: float, nz: float) -> list[tuple]:
        """Per capsule axis end of link ``j`` in the configuration :meth:`place` left
        (``poses``): its position ``(ex, ey, ez)`` (palm frame, m), ``b = n . de/ds`` (m per unit
        fold) and ``A``, the bound of ``|d^2 e/ds^2|`` (:func:`capsule_bounds`). On the general
        chain ``de/ds = sum_k r_k w_k x (e - o_k)`` over the joint axes ``w_k`` and origins ``o_k``."""
        _radius, ends, accel = self.capsules[j]
        p, q = poses[j]
        # joint rates: w_k (palm frame axis) and origin o_k
        rates = []
        for k in range(j + 1):
            o, qk = poses[k]
            rates.append((self.rates[k], quat_rotate(qk, self.joints[k].axis), o))
        out = []
        for e_local, A in zip(ends, accel):
            d = quat_rotate(q, e_local)
            ex, ey, ez = p[0] + d[0], p[1] + d[1], p[2] + d[2]
            vx = vy = vz = 0.0
            for r, w, o in rates:
                dx, dy, dz = ex - o[0], ey - o[1], ez - o[2]
                vx += r * (w[1] * dz - w[2] * dy)
                vy += r * (w[2] * dx - w[0] * dz)
                vz += r * (w[0] * dy - w[1] * dx)
            out.append((ex, ey, ez, nx * vx + ny * vy + nz * vz, A))
        return out

    # ---------------------------------------------------------------- certificates
    def sweep_misses(self, scene: ContactScene, j: int, s0: float, s1: float) -> bool:
        """True when link ``j`` certainly stays clear of every object part over folds [s0, s1]:
        each of its points stays within ``V_j (s1 - s0) / 2`` of where it is at the middle fold,
        so the link's bounding sphere there, grown by that, bounds the whole sweep."""
        lo = scene.links.get(self.links[j])
        if lo is None:
            return True
        cx, cy, cz = self._centre_at(lo, 0.5 * (s0 + s1), j)
        grow = lo.radius + self.speed[j] * 0.5 * (s1 - s0)
        for part in scene.parts:
            if math.sqrt((cx - part.cx) ** 2 + (cy - part.cy) ** 2 + (cz - part.cz) ** 2) - grow - part.radius <= 0.0:
                return False
        return True

    def slab_step(self, scene: ContactScene, j: int, state, wl, wo, lev: float) -> float:
        """A certified clear step (fold) from the configuration :meth:`place` left (``state``),
        from the witness points ``wl`` (link) and ``wo`` (object); 0 when it does not apply. See
        the module docstring: with ``n = (wo - wl) / |wo - wl|`` the object lies in
        ``n . x >= c`` and the capsule of link ``j`` (axis ends ``e_i``, radius ``r``) in
        ``n . x <= max_i n . e_i + r``, so ``d >= c - r - max_i n . e_i(s)``; each
        ``n . e_i(s0 + t) <= n . e_i + b_i t + A_i t^2 / 2`` (``b_i = n . de_i/ds``); the first
        ``t`` where this lower bound falls to ``lev`` ends the step."""
        cap = self.capsules[j]
        if cap is None or wl is None or wo is None:
            return 0.0
        wlx, wly, wlz = wl.tolist() if hasattr(wl, "tolist") else wl
        wox, woy, woz = wo.tolist() if hasattr(wo, "tolist") else wo
        nx, ny, nz = wox - wlx, woy - wly, woz - wlz
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn <= 0.0:
            return 0.0
        nx, ny, nz = nx / nn, ny / nn, nz / nn
        if scene.single_convex:
            # one convex part and coal's exact witness: the part's support plane passes through wo
            c = nx * wox + ny * woy + nz * woz
        else:
            c = scene.support_min((nx, ny, nz))
        radius = cap[0]
        step = math.inf
        for ex, ey, ez, b, A in self._end_motion(j, state, nx, ny, nz):
            m = c - radius - (nx * ex + ny * ey + nz * ez) - lev  # margin of this end's bound
            if m <= 0.0:
                return 0.0
            # smallest t > 0 with A t^2 / 2 + b t = m
            t = (m / b if b > 0.0 else math.inf) if A <= 0.0 else (-b + math.sqrt(b * b + 2.0 * A * m)) / A
            if t < step:
                step = t
        return step


class PlanarSweep(FingerSweep):
    """:class:`FingerSweep` on the finger's planar chain (same methods, plain floats).

    Attributes:
        chain: the :class:`~handgrasp_ros.hand.chain.PlanarChain`.
        shapes: per link, per shape: ``(origin as 9 floats, Q1 q, Q2 q)`` (its quaternion at
            link angle ``phi`` is ``cos(phi/2) Q1 q + sin(phi/2) Q2 q``).
        centre: per link: its bounding-sphere centre as 9 floats (None: no shapes).
        ends: per link: its capsule axis ends as 9 floats each (None: not one capsule).
        accel: per link, per end: ``sum_m cum_m^2 |x_m perp a|`` over the lever vectors ``x_m``
            (the next joint origins, then the end): the planar acceleration bound
            (:meth:`slab_step`).
    """

    def __init__(self, hand: HandGeometry, name: str, chain: PlanarChain) -> None:
        super().__init__(hand, name, chain.links, chain.rates)
        self.chain = chain
        a = chain.axis
        cum = chain.cum

        def perp(x) -> float:  # |x| perpendicular to the joint axis a
            ax = x[0] * a[0] + x[1] * a[1] + x[2] * a[2]
            return math.sqrt(max(0.0, x[0] * x[0] + x[1] * x[1] + x[2] * x[2] - ax * ax))

        self.shapes: list = []
        self.centre: list = []
        self.ends: list = []
        self.accel: list = []
        for k, link in enumerate(chain.links):
            sh = hand.shapes.get(link, [])
            self.shapes.append([(chain.point(s.p), *chain.frame_quats(s.q)) for s in sh])
            self.centre.append(chain.point(_bounding_sphere(sh)[0]) if sh else None)
            cap = self.capsules[k]
            self.ends.append(None if cap is None else [chain.point(e) for e in cap[1]])
            if cap is None:
                self.accel.append(None)
            else:
                base = sum(cum[m] ** 2 * perp(chain.offsets[m]) for m in range(k))
                self.accel.append(tuple(base + cum[k] ** 2 * perp(e) for e in cap[1]))

    # ---------------------------------------------------------------- kinematics
    def _place_link(self, scene: ContactScene, s: float, j: int, o: Vec) -> tuple:
        """Place link ``j`` (joint origin ``o``) at fold s; returns ``(c, sn, u)`` of its angle."""
        h = 0.5 * self.chain.cum[j] * s
        sh = math.sin(h)
        ch = math.cos(h)
        sn = 2.0 * sh * ch
        u = 2.0 * sh * sh
        c = 1.0 - u
        lo = scene.links.get(self.links[j])
        if lo is not None:
            ox, oy, oz = o
            for k, (S, Q1, Q2) in enumerate(self.shapes[j]):
                ps = (ox + c * S[0] + sn * S[3] + u * S[6],
                      oy + c * S[1] + sn * S[4] + u * S[7],
                      oz + c * S[2] + sn * S[5] + u * S[8])
                qs = (ch * Q1[0] + sh * Q2[0], ch * Q1[1] + sh * Q2[1], ch * Q1[2] + sh * Q2[2], ch * Q1[3] + sh * Q2[3])
                scene.set_shape_pose(lo, k, ps, qs)
            Z = self.centre[j]
            lo.world_centre = (ox + c * Z[0] + sn * Z[3] + u * Z[6],
                               oy + c * Z[1] + sn * Z[4] + u * Z[7],
                               oz + c * Z[2] + sn * Z[5] + u * Z[8])
        return c, sn, u

    def place(self, scene: ContactScene, s: float, j: int) -> tuple:  # type: ignore[override]
        """Place link ``j`` at fold ``s`` (the search's hot path); returns the joint origins
        ``o_0..o_j`` and ``(c, sn, u)`` of its angle, what :meth:`slab_step` needs."""
        os = self.chain.origins(s, j)
        return os, self._place_link(scene, s, j, os[-1])

    def place_finger(self, scene: ContactScene, s: float) -> None:
        for j, o in enumerate(self.chain.origins(s, len(self.links) - 1)):
            self._place_link(scene, s, j, o)

    def _centre_at(self, lo, s: float, j: int) -> Vec:
        ox, oy, oz = self.chain.origins(s, j)[j]
        phi = self.chain.cum[j] * s
        c, sn = math.cos(phi), math.sin(phi)
        u = 1.0 - c
        Z = self.centre[j]
        return ox + c * Z[0] + sn * Z[3] + u * Z[6], oy + c * Z[1] + sn * Z[4] + u * Z[7], oz + c * Z[2] + sn * Z[5] + u * Z[8]

    def _end_motion(self, j: int, state, nx: float, ny: float, nz: float) -> list[tuple]:
        """:meth:`FingerSweep._end_motion` on the planar chain (``state``: what :meth:`place`
        returned): every joint axis is ``w``, so an end's velocity is ``w x (cum_j e - sum_k r_k
        o_k)``; and its acceleration along ``n`` is ``-sum_m cum_m^2 n . (R_m x_m)_perp``
        (``x_m``: the lever vectors of the chain to the end, ``perp``: normal to ``w``), at most
        ``|n_perp| sum_m cum_m^2 |x_m perp|``: a sharper ``A`` than the direction-free bound of
        :func:`capsule_bounds` (the smaller is used)."""
        os, (c, sn, u) = state
        accel = self.capsules[j][2]
        pl = self.chain
        wx, wy, wz = pl.w
        nw = nx * wx + ny * wy + nz * wz
        perp = math.sqrt(max(0.0, 1.0 - nw * nw))
        ox, oy, oz = os[j]
        cj = pl.cum[j]
        rx = ry = rz = 0.0
        for k in range(j + 1):
            r = pl.rates[k]
            o = os[k]
            rx += r * o[0]
            ry += r * o[1]
            rz += r * o[2]
        out = []
        for X, A, Ap in zip(self.ends[j], accel, self.accel[j]):
            Ap *= perp
            if Ap < A:
                A = Ap
            ex = ox + c * X[0] + sn * X[3] + u * X[6]
            ey = oy + c * X[1] + sn * X[4] + u * X[7]
            ez = oz + c * X[2] + sn * X[5] + u * X[8]
            dx, dy, dz = cj * ex - rx, cj * ey - ry, cj * ez - rz
            out.append((ex, ey, ez, nx * (wy * dz - wz * dy) + ny * (wz * dx - wx * dz) + nz * (wx * dy - wy * dx), A))
        return out
