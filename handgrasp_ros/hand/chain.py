"""The hand's kinematic tree, read from its URDF once, and one planar chain per finger.

:class:`HandTree` is the one parse of a URDF in the package: the joints (origin, axis, type), the
root link and every link's collision elements as plain numbers (a ``<cylinder>`` capped by two
``<sphere>`` elements of its radius at its axis ends, as :mod:`handgrasp_ros.hand.urdf` writes a
finger link, is one capsule). Pinocchio (:class:`~handgrasp_ros.kinematics.model.HandKinematics`)
loads the same text and stays the reference model; the collision library objects are built from
these elements by :class:`~handgrasp_ros.contacts.hand_geometry.HandGeometry`.

Two forward kinematics use the tree, and every fast path in the package goes through them:

* the **general chain** (:func:`chain_poses`, :meth:`HandTree.link_pose`,
  :meth:`HandTree.joint_frames`): quaternions along any serial chain of revolute, continuous,
  prismatic and fixed joints;
* the **planar chain** (:class:`PlanarChain`), built once per finger whose joints all turn about
  one axis ``a`` (the same unit vector in every joint frame, no fixed rotation after the first
  joint: the suite's hands). Link ``k`` then has orientation ``B0 Rot_a(phi_k)`` with
  ``phi_k = theta_0 + ... + theta_k`` (``B0``: palm <- first joint frame), and by Rodrigues
  ``B0 Rot_a(phi) = c M1 + sn M2 + u M3`` (``c = cos phi``, ``sn = sin phi``, ``u = 1 - c``;
  ``M1 = B0``, ``M2 = B0 [a]x``, ``M3 = (B0 a) a^T``), so a point ``x`` fixed in link ``k`` is
  ``o_k + c X1 + sn X2 + u X3`` with ``X_i = M_i x`` precomputed (:meth:`PlanarChain.point`),
  every joint axis is ``w = B0 a`` in the palm frame, and a frame's quaternion is
  ``ch Q1 + sh Q2`` (``ch, sh``: cos and sin of ``phi / 2``; ``Q1 = q0``, ``Q2 = q0 (0, a)``).
  One sin/cos per link gives a configuration. It serves FABRIK (the finger plane, the link
  lengths and the forward kinematics in that plane, :func:`plane_tip` and its siblings,
  :mod:`~handgrasp_ros.kinematics.fabrik`), the fold Jacobians
  (:meth:`~handgrasp_ros.kinematics.model.HandKinematics.fold_jacobians`), the first-contact
  search and the compiled kernel's finger buffer (:mod:`~handgrasp_ros.contacts.kernel`).

A finger that is not planar gets no planar chain: :func:`planar_chain` returns the reason
instead (e.g. a tilted joint axis), and every user falls back to the general chain and keeps
the reason per finger (``HandKinematics.not_planar``, ``FirstContactSolver.not_planar``,
``FabrikSolver.declined``: FABRIK's 2-D model has no general fallback). Poses are ``(p, q)``:
position (m, palm frame) and unit quaternion ``(w, x, y, z)`` of palm <- frame
(:mod:`handgrasp_ros.spatial`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from handgrasp_ros.exceptions import UrdfError
from handgrasp_ros.hand.config import HandConfig
from handgrasp_ros.spatial import Quat, Vec, quat_axis_angle, quat_from_rpy, quat_mul, quat_rotate, quat_to_matrix

_IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)
_REVOLUTE = ("revolute", "continuous")


# ------------------------------------------------------------------------ data
@dataclass(frozen=True)
class JointInfo:
    """A URDF joint: parent/child links, origin ``(p, q)`` in the parent frame (m, quaternion),
    unit axis in the joint frame, type (``revolute``, ``continuous``, ``prismatic``, ``fixed``)."""

    name: str
    parent: str
    child: str
    p: Vec
    q: Quat
    axis: Vec
    kind: str


@dataclass(frozen=True)
class CollisionElement:
    """One collision element of a link, in the link frame, as numbers (no collision library).

    Attributes:
        link: the link's name.
        kind: ``capsule`` (a cylinder with its two end spheres), ``cylinder``, ``sphere``, ``box``
            or ``mesh``.
        p: element frame origin in the link frame, m.
        q: element frame orientation in the link frame, quaternion (w, x, y, z); a capsule's or
            cylinder's axis is the element frame's z.
        radius: capsule / cylinder / sphere radius, m (0 otherwise).
        half_length: half the capsule / cylinder axis length, m (0 otherwise).
        size: a box's edge lengths, m.
        filename: a mesh's file name as written in the URDF.
        scale: a mesh's per-axis scale.
    """

    link: str
    kind: str
    p: Vec
    q: Quat
    radius: float = 0.0
    half_length: float = 0.0
    size: Vec = (0.0, 0.0, 0.0)
    filename: str = ""
    scale: Vec = (1.0, 1.0, 1.0)

    def axis_ends(self) -> tuple[Vec, Vec]:
        """A capsule's or cylinder's axis ends in the link frame, m: ``p -+ R(q) (0, 0, h)``."""
        ends = []
        for sign in (-1.0, 1.0):
            ax = quat_rotate(self.q, (0.0, 0.0, sign * self.half_length))
            ends.append((self.p[0] + ax[0], self.p[1] + ax[1], self.p[2] + ax[2]))
        return ends[0], ends[1]


# ------------------------------------------------------------------------ the tree
@dataclass
class HandTree:
    """The URDF's links, joints and collision elements (one parse, :meth:`from_urdf`).

    Attributes:
        root: the root link (``palm``).
        joints: child link name -> the joint that moves it.
        collisions: link name -> its collision elements (links without any are absent).
    """

    root: str
    joints: dict[str, JointInfo]
    collisions: dict[str, list[CollisionElement]]
    _chains: dict[str, list[JointInfo]] = field(default_factory=dict, repr=False)

    @classmethod
    def from_urdf(cls, urdf: str) -> HandTree:
        """Parse a URDF text; :class:`UrdfError` naming what is wrong."""
        try:
            robot = ET.fromstring(urdf)
        except ET.ParseError as e:
            raise UrdfError(f"URDF is not valid XML: {e}") from None
        collisions: dict[str, list[CollisionElement]] = {}
        for link in robot.findall("link"):
            name = link.get("name", "")
            parsed = _collision_elements(name, link.findall("collision"))
            if parsed:
                collisions[name] = parsed
        joints: dict[str, JointInfo] = {}
        for j in robot.findall("joint"):
            p, q = _origin(j)
            ax_el = j.find("axis")
            axis = _floats(ax_el.get("xyz", "1 0 0") if ax_el is not None else "1 0 0", 3)
            n = math.sqrt(sum(a * a for a in axis)) or 1.0
            parent, child = j.find("parent"), j.find("child")
            if parent is None or child is None:
                raise UrdfError(f"URDF joint {j.get('name')!r} lacks a parent or child")
            joints[child.get("link", "")] = JointInfo(
                name=j.get("name", ""), parent=parent.get("link", ""), child=child.get("link", ""),
                p=p, q=q, axis=tuple(a / n for a in axis), kind=j.get("type", "fixed"),  # type: ignore[arg-type]
            )
        children = set(joints)
        roots = [l.get("name", "") for l in robot.findall("link") if l.get("name") not in children]
        if len(roots) != 1:
            raise UrdfError(f"URDF must have exactly one root link, found {roots}")
        return cls(root=roots[0], joints=joints, collisions=collisions)

    @classmethod
    def from_config(cls, config: HandConfig) -> HandTree:
        """The tree of the URDF generated from a hand description (:mod:`handgrasp_ros.hand.urdf`)."""
        from handgrasp_ros.hand.urdf import generate_urdf

        return cls.from_urdf(generate_urdf(config))

    def finger_chains(self, config: HandConfig) -> dict[str, PlanarChain | str]:
        """Per finger of ``config``: its :class:`PlanarChain` (cam rates from the config), or
        the reason it is not planar."""
        return {f.name: planar_chain(self, f.link_names, [float(r) for r in f.joint_per_fold], f.tip_frame)
                for f in config.fingers}

    @property
    def joint_names(self) -> frozenset[str]:
        return frozenset(j.name for j in self.joints.values())

    def chain(self, link: str) -> list[JointInfo]:
        """Joints from the root down to ``link`` (root first; cached)."""
        out = self._chains.get(link)
        if out is None:
            out, at = [], link
            while at in self.joints:
                j = self.joints[at]
                out.append(j)
                at = j.parent
            out = self._chains[link] = out[::-1]
        return out

    def capsule(self, link: str) -> tuple[float, tuple[Vec, Vec]] | None:
        """``(radius, (e0, e1))`` when the link's collision geometry is one capsule (axis ends in
        the link frame, m), else None."""
        el = self.collisions.get(link, [])
        if len(el) != 1 or el[0].kind != "capsule":
            return None
        return el[0].radius, el[0].axis_ends()

    # ---------------------------------------------------------------- general chain
    def link_pose(self, link: str, angles: Mapping[str, float]) -> tuple[Vec, Quat]:
        """Pose palm <- link for joint values by joint name (rad or m; absent = 0)."""
        chain = self.chain(link)
        if not chain:
            return (0.0, 0.0, 0.0), _IDENTITY
        return chain_poses((0.0, 0.0, 0.0), _IDENTITY, chain, [angles.get(j.name, 0.0) for j in chain])[-1]

    def joint_frames(self, link: str, angles: Mapping[str, float],
                     pose: bool = True) -> tuple[list[tuple[str, Vec, Vec]], Vec, Quat | None]:
        """Along the chain root -> ``link`` at joint ``angles`` (rad, by name; missing = 0): per
        revolute joint ``(name, o, w)`` (origin and unit axis, palm frame), and the pose ``(p, q)``
        of ``link`` (q None with ``pose=False``, which skips the last joint's rotation). Only
        revolute, continuous and fixed joints (:class:`UrdfError` otherwise)."""
        p: Vec = (0.0, 0.0, 0.0)
        q: Quat = _IDENTITY
        frames = []
        chain = self.chain(link)
        last = len(chain) - 1
        for i, j in enumerate(chain):
            d = quat_rotate(q, j.p)
            p = (p[0] + d[0], p[1] + d[1], p[2] + d[2])
            if j.q != _IDENTITY:
                q = quat_mul(q, j.q)
            if j.kind in _REVOLUTE:
                frames.append((j.name, p, quat_rotate(q, j.axis)))
                if i == last and not pose:
                    return frames, p, None
                q = quat_mul(q, quat_axis_angle(j.axis, float(angles.get(j.name, 0.0))))
            elif j.kind != "fixed":
                raise UrdfError(f"URDF joint {j.name!r} is {j.kind}: only revolute, continuous and fixed joints are supported")
        return frames, p, q


def chain_poses(base_p: Vec, base_q: Quat, joints: Sequence[JointInfo], values: Sequence[float]) -> list[tuple[Vec, Quat]]:
    """Poses palm <- child link of each joint of a serial chain (the general forward kinematics):
    from the parent pose ``(base_p, base_q)`` of the first joint, per joint ``p += R(q) p_j``,
    ``q = q q_j``, then a revolute joint turns ``q`` by ``values[k]`` (rad) about its axis and a
    prismatic one moves ``p`` by ``values[k]`` (m) along it."""
    p, q = base_p, base_q
    out = []
    for j, v in zip(joints, values):
        o = quat_rotate(q, j.p)
        p = (p[0] + o[0], p[1] + o[1], p[2] + o[2])
        if j.q != _IDENTITY:
            q = quat_mul(q, j.q)
        if j.kind in _REVOLUTE:
            q = quat_mul(q, quat_axis_angle(j.axis, v))
        elif j.kind == "prismatic":
            d = quat_rotate(q, j.axis)
            p = (p[0] + v * d[0], p[1] + v * d[1], p[2] + v * d[2])
        out.append((p, q))
    return out


def point_velocity(frames: Sequence[tuple[str, Vec, Vec]], point: Sequence[float], rates: Mapping[str, float]) -> Vec:
    """Velocity (m per unit of the rates) of a point (palm frame) fixed to the link whose chain
    ``frames`` are (:meth:`HandTree.joint_frames`, :meth:`PlanarChain.joint_frames`), for joint
    rates per joint name (others 0): ``v = sum_k rate_k w_k x (p - o_k)``."""
    px, py, pz = (float(x) for x in point)
    vx = vy = vz = 0.0
    for name, o, w in frames:
        r = rates.get(name)
        if r:
            dx, dy, dz = px - o[0], py - o[1], pz - o[2]
            vx += r * (w[1] * dz - w[2] * dy)
            vy += r * (w[2] * dx - w[0] * dz)
            vz += r * (w[0] * dy - w[1] * dx)
    return vx, vy, vz


# ------------------------------------------------------------------------ planar chain
# 3x3 matrices as 9 floats, row-major: the planar chain's precomputed terms are plain floats
def _mat9(q: Quat) -> tuple:
    """Rotation matrix of a unit quaternion (:func:`~handgrasp_ros.spatial.quat_to_matrix`)."""
    return tuple(quat_to_matrix(q).ravel().tolist())


def _mm9(A: tuple, B: tuple) -> tuple:
    return tuple(sum(A[3 * i + k] * B[3 * k + j] for k in range(3)) for i in range(3) for j in range(3))


def _mv9(A: tuple, v) -> Vec:
    return tuple(A[3 * i] * v[0] + A[3 * i + 1] * v[1] + A[3 * i + 2] * v[2] for i in range(3))  # type: ignore[return-value]


@dataclass(frozen=True)
class PlanarChain:
    """One finger whose joints all turn about one axis (see the module docstring).

    Attributes:
        links: the finger's links, proximal first.
        joint_names: the joint moving each link.
        rates: ``dtheta_k/ds`` per joint (rad per unit fold, the cam).
        cum: ``phi_k / s = sum_{m <= k} dtheta_m/ds`` per link.
        o0: the first joint's origin, palm frame, m (fixed).
        q0: palm <- first joint frame at zero angle (``B0``), quaternion.
        axis: the joint axis ``a`` in the joint frames (unit).
        w: every joint's axis in the palm frame, ``B0 a`` (unit; constant over folds).
        step: per link ``k < n - 1``: the next joint origin ``x_{k+1}`` as :meth:`point` (9 floats).
        offsets: per link ``k < n - 1``: ``x_{k+1}``, the next joint's origin in link ``k``, m.
        lengths: ``|x_{k+1}|`` per link ``k < n - 1``, m (joint to joint).
        tip: the fingertip frame's origin in the distal link (m), or None without a tip frame.
        tip_X: ``tip`` as :meth:`point` (None without a tip frame).
        capsules: per link ``(radius, (e0, e1))`` when its collision geometry is one capsule
            (axis ends in the link frame, m), else None.
    """

    links: tuple[str, ...]
    joint_names: tuple[str, ...]
    rates: tuple[float, ...]
    cum: tuple[float, ...]
    o0: Vec
    q0: Quat
    axis: Vec
    w: Vec
    step: tuple[tuple, ...]
    offsets: tuple[Vec, ...]
    lengths: tuple[float, ...]
    tip: Vec | None
    tip_X: tuple | None
    capsules: tuple
    _M: tuple = field(repr=False, default=())  # (M1, M2, M3), 9 floats each
    _Q: tuple = field(repr=False, default=())  # (Q1, Q2)

    @property
    def n(self) -> int:
        return len(self.links)

    def point(self, x: Sequence[float]) -> tuple:
        """A point fixed in a link (link frame, m) as 9 floats ``(X1, X2, X3)``: at link angle
        ``phi`` it is ``o_k + cos(phi) X1 + sin(phi) X2 + (1 - cos(phi)) X3`` (palm frame)."""
        M1, M2, M3 = self._M
        return (*_mv9(M1, x), *_mv9(M2, x), *_mv9(M3, x))

    def frame_quats(self, q: Quat) -> tuple[Quat, Quat]:
        """``(Q1 q, Q2 q)``: a frame at orientation ``q`` in a link has, at link angle ``phi``,
        the palm quaternion ``cos(phi/2) Q1 q + sin(phi/2) Q2 q``."""
        Q1, Q2 = self._Q
        return quat_mul(Q1, q), quat_mul(Q2, q)

    def origins(self, s: float, j: int) -> list[Vec]:
        """Joint origins ``o_0..o_j`` (palm frame, m) at fold ``s`` (the search's hot path)."""
        ox, oy, oz = self.o0
        out = [self.o0]
        cum = self.cum
        for k in range(j):
            sh = math.sin(0.5 * cum[k] * s)
            ch = math.cos(0.5 * cum[k] * s)
            sn = 2.0 * sh * ch
            u = 2.0 * sh * sh
            c = 1.0 - u
            X = self.step[k]
            ox += c * X[0] + sn * X[3] + u * X[6]
            oy += c * X[1] + sn * X[4] + u * X[7]
            oz += c * X[2] + sn * X[5] + u * X[8]
            out.append((ox, oy, oz))
        return out

    def origins_at(self, theta: Sequence[float], j: int) -> tuple[list[Vec], float]:
        """Joint origins ``o_0..o_j`` (palm frame, m) at joint angles ``theta`` (rad, the
        finger's order), and link ``j``'s absolute angle ``phi_j``."""
        ox, oy, oz = self.o0
        out = [self.o0]
        phi = float(theta[0])
        for k in range(j):
            c, sn = math.cos(phi), math.sin(phi)
            u = 1.0 - c
            X = self.step[k]
            ox += c * X[0] + sn * X[3] + u * X[6]
            oy += c * X[1] + sn * X[4] + u * X[7]
            oz += c * X[2] + sn * X[5] + u * X[8]
            out.append((ox, oy, oz))
            phi += float(theta[k + 1])
        return out, phi

    def joint_frames(self, theta: Sequence[float], j: int) -> list[tuple[str, Vec, Vec]]:
        """``(name, o_k, w)`` of joints ``0..j`` at joint angles ``theta`` (rad): what
        :func:`point_velocity` takes (:meth:`HandTree.joint_frames` for any chain)."""
        os, _phi = self.origins_at(theta, j)
        w, names = self.w, self.joint_names
        return [(names[k], o, w) for k, o in enumerate(os)]

    def tip_position(self, theta: Sequence[float]) -> Vec:
        """The fingertip frame's origin (palm frame, m) at joint angles ``theta`` (rad)."""
        os, phi = self.origins_at(theta, self.n - 1)
        c = math.cos(phi)
        return self.at(self.tip_X, os[-1], c, math.sin(phi), 1.0 - c)  # type: ignore[arg-type]

    @staticmethod
    def at(X: Sequence[float], o: Vec, c: float, sn: float, u: float) -> Vec:
        """The palm-frame point of a precomputed :meth:`point` ``X`` on a link with joint origin
        ``o`` and angle terms ``c, sn, u`` (cos, sin, 1 - cos)."""
        return (o[0] + c * X[0] + sn * X[3] + u * X[6], o[1] + c * X[1] + sn * X[4] + u * X[7],
                o[2] + c * X[2] + sn * X[5] + u * X[8])

    def plane(self) -> tuple[Vec, Vec, Vec, tuple[float, ...]] | str:
        """The finger plane of a straight finger: ``(ex, ew, w, L)`` with ``ex`` the finger's
        direction at zero angles, ``ew = B0 (a x x_1 / |x_1|)`` the direction it flexes toward
        (a link at angle ``phi`` points along ``cos(phi) ex + sin(phi) ew``), ``w`` the axis and
        ``L`` the joint-to-joint and distal-to-tip lengths (m) — the 2-D model of FABRIK
        (Hwang 2025's ``seg_end = base + L (cos th, 0, -sin th)``); or the reason it does not
        apply (a link vector off the line of the first, along the axis, or no tip frame)."""
        if self.tip is None:
            return f"{self.links[-1]} has no fingertip frame"
        vecs = [self._link_vector(k) for k in range(self.n)]
        first = vecs[0]
        L0 = math.sqrt(sum(c * c for c in first))
        if L0 <= 0.0:
            return f"{self.links[0]}: the next joint is at the joint origin"
        d = tuple(c / L0 for c in first)
        a = self.axis
        lengths = []
        for link, v in zip(self.links, vecs):
            Lk = math.sqrt(sum(c * c for c in v))
            off = math.sqrt(sum((v[i] - Lk * d[i]) ** 2 for i in range(3)))
            if off > 1e-12 * max(Lk, 1.0):
                return f"{link}: its link vector {tuple(round(c, 9) for c in v)} is off the finger's line {d}"
            lengths.append(Lk)
        if abs(sum(a[i] * d[i] for i in range(3))) > 1e-12:
            return f"the finger's line {d} is not perpendicular to its joint axis {a}"
        ad = (a[1] * d[2] - a[2] * d[1], a[2] * d[0] - a[0] * d[2], a[0] * d[1] - a[1] * d[0])
        return quat_rotate(self.q0, d), quat_rotate(self.q0, ad), self.w, tuple(lengths)

    def _link_vector(self, k: int) -> Vec:
        """Link ``k``'s vector to the next joint (the tip for the distal link), link frame, m."""
        return self.offsets[k] if k < self.n - 1 else self.tip  # type: ignore[return-value]


def plane_links(lengths: Sequence[float], theta: Sequence[float]) -> tuple[list[float], list[float]]:
    """Link vectors ``L_k (cos phi_k, sin phi_k)`` in the finger plane of :meth:`PlanarChain.plane`
    (m), ``phi_k = theta_0 + ... + theta_k`` (rad): the planar forward kinematics, per link."""
    cu, sw = [], []
    phi = 0.0
    for L, th in zip(lengths, theta):
        phi += th
        cu.append(L * math.cos(phi))
        sw.append(L * math.sin(phi))
    return cu, sw


def plane_points(lengths: Sequence[float], theta: Sequence[float]) -> tuple[list[float], list[float]]:
    """Joint positions ``P_0 = 0 .. P_n`` (the tip) in the finger plane, m: ``(u's, w's)``."""
    pu = [0.0] * (len(lengths) + 1)
    pw = [0.0] * (len(lengths) + 1)
    phi = 0.0
    for k, (L, th) in enumerate(zip(lengths, theta)):
        phi += th
        pu[k + 1] = pu[k] + L * math.cos(phi)
        pw[k + 1] = pw[k] + L * math.sin(phi)
    return pu, pw


def plane_tip(lengths: Sequence[float], theta: Sequence[float]) -> tuple[float, float]:
    """The tip ``(u, w)`` in the finger plane, m: ``sum_k L_k (cos phi_k, sin phi_k)``."""
    u = w = phi = 0.0
    for L, th in zip(lengths, theta):
        phi += th
        u += L * math.cos(phi)
        w += L * math.sin(phi)
    return u, w


def plane_tips(lengths: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`plane_tip` of many configurations ``theta`` (N, n) at once: (N,) u's and w's, m."""
    phi = np.cumsum(theta, axis=1)
    return (lengths * np.cos(phi)).sum(1), (lengths * np.sin(phi)).sum(1)


def planar_chain(tree: HandTree, links: Sequence[str], rates: Sequence[float],
                 tip: str | None = None) -> PlanarChain | str:
    """The :class:`PlanarChain` of one finger (its ``links``, proximal first, with the cam
    ``rates`` dtheta/ds, and its fingertip frame ``tip``), or the reason it is not planar."""
    joints = []
    for link in links:
        if link not in tree.joints:
            return f"{link} is moved by no joint"
        joints.append(tree.joints[link])
    if not joints:
        return "the finger has no joints"
    for j in joints:
        if j.kind not in _REVOLUTE:
            return f"joint {j.name} is {j.kind}, not revolute"
    a = joints[0].axis
    for j in joints[1:]:
        if max(abs(x - y) for x, y in zip(j.axis, a)) > 0.0:
            return f"joint {j.name} turns about {j.axis}, joint {joints[0].name} about {a}: the axes are not parallel"
        if j.q != _IDENTITY:
            return f"joint {j.name}'s origin has a fixed rotation {j.q} (w, x, y, z)"
    for prev, j in zip(joints, joints[1:]):
        if j.parent != prev.child:
            return f"joint {j.name} hangs on {j.parent}, not on {prev.child}"
    base_p, base_q = tree.link_pose(joints[0].parent, {})
    q0 = quat_mul(base_q, joints[0].q)
    o = quat_rotate(base_q, joints[0].p)
    o0 = (base_p[0] + o[0], base_p[1] + o[1], base_p[2] + o[2])
    M1 = _mat9(q0)
    K = (0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
    M2 = _mm9(M1, K)
    b = _mv9(M1, a)
    M3 = tuple(b[i] * a[j] for i in range(3) for j in range(3))
    tip_p = None
    if tip is not None and tip in tree.joints and tree.joints[tip].parent == links[-1] and tree.joints[tip].kind == "fixed":
        tip_p = tree.joints[tip].p
    cum, acc = [], 0.0
    for r in rates:
        acc += float(r)
        cum.append(acc)
    chain = PlanarChain(
        links=tuple(links), joint_names=tuple(j.name for j in joints), rates=tuple(float(r) for r in rates),
        cum=tuple(cum), o0=o0, q0=q0, axis=a, w=b, step=(), offsets=tuple(j.p for j in joints[1:]), lengths=tuple(math.sqrt(sum(c * c for c in j.p)) for j in joints[1:]),
        tip=tip_p, tip_X=None, capsules=tuple(tree.capsule(l) for l in links), _M=(M1, M2, M3),
        _Q=(q0, quat_mul(q0, (0.0, a[0], a[1], a[2]))))
    object.__setattr__(chain, "step", tuple(chain.point(j.p) for j in joints[1:]))
    object.__setattr__(chain, "tip_X", None if tip_p is None else chain.point(tip_p))
    return chain


# ------------------------------------------------------------------------ parsing
def _floats(text: str, n: int) -> list[float]:
    try:
        vals = [float(t) for t in text.split()]
    except ValueError:
        raise UrdfError(f"URDF: {text!r} is not {n} numbers") from None
    if len(vals) != n:
        raise UrdfError(f"URDF: {text!r} is not {n} numbers")
    return vals


def _origin(el: ET.Element) -> tuple[Vec, Quat]:
    o = el.find("origin")
    xyz = _floats(o.get("xyz", "0 0 0"), 3) if o is not None else [0.0, 0.0, 0.0]
    rpy = _floats(o.get("rpy", "0 0 0"), 3) if o is not None else [0.0, 0.0, 0.0]
    return tuple(xyz), quat_from_rpy(rpy)  # type: ignore[return-value]


def _norm(v: Sequence[float]) -> float:
    return math.sqrt(sum(c * c for c in v))


def _collision_elements(link: str, collisions: list[ET.Element]) -> list[CollisionElement]:
    """A link's ``<collision>`` elements: capsules (a cylinder merged with the two spheres
    capping its axis ends) first, then the others in document order."""
    raw = []  # (kind, attrs, p, q)
    for c in collisions:
        g = c.find("geometry")
        if g is None or len(g) == 0:
            continue
        el = g[0]
        p, q = _origin(c)
        raw.append((el.tag, el.attrib, p, q))
    out: list[CollisionElement] = []
    used = set()

    def number(attrs, key: str, kind: str) -> float:
        try:
            return float(attrs[key])
        except (KeyError, ValueError):
            raise UrdfError(f"URDF link {link!r}: <{kind}> needs a numeric {key}") from None

    for i, (kind, attrs, p, q) in enumerate(raw):
        if kind != "cylinder":
            continue
        r, length = number(attrs, "radius", kind), number(attrs, "length", kind)
        axis = quat_rotate(q, (0.0, 0.0, 1.0))
        ends = [tuple(p[k] + s * 0.5 * length * axis[k] for k in range(3)) for s in (-1.0, 1.0)]
        caps = []
        for end in ends:
            for k, (kind2, attrs2, p2, _q2) in enumerate(raw):
                if kind2 == "sphere" and k not in used and k not in caps \
                        and abs(number(attrs2, "radius", kind2) - r) < 1e-12 and _norm([p2[m] - end[m] for m in range(3)]) < 1e-9:
                    caps.append(k)
                    break
        if len(caps) == 2:
            used.update([i, *caps])
            out.append(CollisionElement(link, "capsule", p, q, r, 0.5 * length))
    for i, (kind, attrs, p, q) in enumerate(raw):
        if i in used:
            continue
        if kind == "cylinder":
            out.append(CollisionElement(link, "cylinder", p, q, number(attrs, "radius", kind), 0.5 * number(attrs, "length", kind)))
        elif kind == "sphere":
            out.append(CollisionElement(link, "sphere", p, q, number(attrs, "radius", kind)))
        elif kind == "box":
            out.append(CollisionElement(link, "box", p, q, size=tuple(_floats(attrs.get("size", ""), 3))))  # type: ignore[arg-type]
        elif kind == "mesh":
            out.append(CollisionElement(link, "mesh", p, q, filename=attrs.get("filename", ""),
                                        scale=tuple(_floats(attrs.get("scale", "1 1 1"), 3))))  # type: ignore[arg-type]
        else:
            raise UrdfError(f"URDF link {link!r}: unsupported collision geometry <{kind}>")
    return out
