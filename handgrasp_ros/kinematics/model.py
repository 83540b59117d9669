"""Forward kinematics and Jacobians of the hand, with Pinocchio, from the generated URDF.

Pinocchio orders joints by name, not by chain, so ``q`` is always filled through
each joint's ``idx_q``; callers use the suite's joint order
(:attr:`HandConfig.joint_names`: thumb, index, middle, ring, pinky; MCP first).
Every vector is in the palm frame (the URDF root), metres.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from handgrasp_ros.exceptions import JointStateError, UrdfError
from handgrasp_ros.hand.cable import CableModel
from handgrasp_ros.hand.chain import HandTree, PlanarChain, point_velocity
from handgrasp_ros.hand.config import HandConfig, load_hand_config
from handgrasp_ros.hand.urdf import generate_urdf


class HandKinematics:
    """The 14-DOF hand (no mimic: every joint free) for FK and Jacobians.

    Args:
        config: the hand description; the URDF is generated from it unless given.
        urdf: URDF text to load instead (must describe the same joints).
    """

    def __init__(self, config: HandConfig | None = None, urdf: str | None = None) -> None:
        self.config = config if config is not None else load_hand_config()
        self.cable = CableModel(self.config)
        self.urdf = urdf if urdf is not None else generate_urdf(self.config)
        #: the URDF, parsed once (joints, collision elements); HandGeometry and the chains read it
        self.tree = HandTree.from_urdf(self.urdf)
        self.joint_names: tuple[str, ...] = self.config.joint_names
        missing = [j for j in self.joint_names if j not in self.tree.joint_names]
        if missing:
            raise UrdfError(f"the URDF lacks joints {missing}")
        #: finger -> its planar chain (the fast path of FK, fold Jacobians, FABRIK, first contact)
        self.planar_chains: dict[str, PlanarChain] = {}
        #: finger -> why it has no planar chain (those fingers use the tree's general chain)
        self.not_planar: dict[str, str] = {}
        for name, chain in self.tree.finger_chains(self.config).items():
            if isinstance(chain, str):
                self.not_planar[name] = chain
            else:
                self.planar_chains[name] = chain
        self._name_to_suite = {j: i for i, j in enumerate(self.joint_names)}
        self.tip_frames = tuple(f.tip_frame for f in self.config.fingers)
        self.link_names = ("palm",) + tuple(l for f in self.config.fingers for l in f.link_names)
        self._finger_of_link = {l: f.name for f in self.config.fingers for l in f.link_names}
        self._fold_rates = {f.name: dict(zip(f.joint_names, self.cable.joint_per_fold(f.name).tolist()))
                            for f in self.config.fingers}
        self._slices = {f.name: self.cable.finger_slice(f.name) for f in self.config.fingers}
        self._link_index = {l: k for f in self.config.fingers for k, l in enumerate(f.link_names)}
        self._pin = None
        if urdf is not None:  # a given URDF is checked now; the generated one when first needed
            self._load_pinocchio()

    def _load_pinocchio(self):
        """Pinocchio and the model, built on first use: nodes that need no FK (contact_node,
        grasp_node) never import it (~24 MB resident)."""
        if self._pin is not None:
            return self._pin
        import pinocchio as pin

        try:
            model = pin.buildModelFromXML(self.urdf)
        except (RuntimeError, ValueError) as e:
            raise UrdfError(f"Pinocchio cannot load the URDF: {e}") from None
        missing = [j for j in self.joint_names if not model.existJointName(j)]
        if missing:
            raise UrdfError(f"the URDF lacks joints {missing}")
        self._model, self._data = model, model.createData()
        # suite order -> Pinocchio q / v index
        self._q_index = np.array([model.joints[model.getJointId(j)].idx_q for j in self.joint_names])
        self._v_index = np.array([model.joints[model.getJointId(j)].idx_v for j in self.joint_names])
        self._tip_ids = [model.getFrameId(t) for t in self.tip_frames]
        self._link_ids = {l: model.getFrameId(l) for l in self.link_names}
        self._q = pin.neutral(model)
        self._pin = pin
        return pin

    @property
    def model(self):
        """The Pinocchio model (14 free joints)."""
        self._load_pinocchio()
        return self._model

    @property
    def data(self):
        """Its Pinocchio data."""
        self._load_pinocchio()
        return self._data

    @classmethod
    def from_urdf_file(cls, path: str | Path, config: HandConfig | None = None) -> HandKinematics:
        return cls(config=config, urdf=Path(path).read_text())

    # -- joint vectors ------------------------------------------------------------------
    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def q_from_angles(self, angles: Sequence[float] | np.ndarray) -> np.ndarray:
        """Pinocchio q from joint angles in the suite's order (rad)."""
        a = self._angle_vector(angles)
        self._load_pinocchio()
        q = self._q.copy()
        q[self._q_index] = a
        return q

    def angles_from_named(self, names: Sequence[str], positions: Sequence[float], *, require_all: bool = True) -> np.ndarray:
        """Joint angles in suite order from a (names, positions) pair like a JointState.

        Raises :class:`JointStateError` for unknown names, a length mismatch,
        non-finite values or (with ``require_all``) missing joints.
        """
        if len(names) != len(positions):
            raise JointStateError(f"{len(names)} joint names but {len(positions)} positions")
        unknown = [n for n in names if n not in self._name_to_suite]
        if unknown:
            raise JointStateError(f"unknown joint names {unknown}")
        pos = np.asarray(positions, dtype=float)
        if not np.all(np.isfinite(pos)):
            bad = [n for n, p in zip(names, pos) if not np.isfinite(p)]
            raise JointStateError(f"non-finite positions for joints {bad}")
        if require_all and len(set(names)) != self.n_joints:
            missing = [j for j in self.joint_names if j not in set(names)]
            raise JointStateError(f"joint state lacks joints {missing}")
        out = np.zeros(self.n_joints)
        for n, p in zip(names, pos):
            out[self._name_to_suite[n]] = p
        return out

    def angles_from_folds(self, s: float | Sequence[float] | Mapping[str, float]) -> np.ndarray:
        """Joint angles (suite order) for one fold or one fold per finger, through the cam."""
        return self.cable.joint_angles(s)

    # -- forward kinematics -------------------------------------------------------------
    def _fk(self, angles: np.ndarray) -> None:
        q = self.q_from_angles(angles)
        self._pin.framesForwardKinematics(self._model, self._data, q)

    def fingertip_positions(self, angles: Sequence[float] | np.ndarray) -> np.ndarray:
        """(5, 3) fingertip positions, palm frame, m, in finger order."""
        self._fk(np.asarray(angles, dtype=float))
        return np.array([self.data.oMf[i].translation for i in self._tip_ids])

    def fingertip_poses(self, angles: Sequence[float] | np.ndarray) -> list[np.ndarray]:
        """Fingertip poses (4x4 homogeneous, palm <- tip) in finger order."""
        self._fk(np.asarray(angles, dtype=float))
        return [self.data.oMf[i].homogeneous.copy() for i in self._tip_ids]

    def link_poses(self, angles: Sequence[float] | np.ndarray) -> dict[str, np.ndarray]:
        """Pose (4x4, palm <- link) of every link, including ``palm``."""
        self._fk(np.asarray(angles, dtype=float))
        return {l: self.data.oMf[i].homogeneous.copy() for l, i in self._link_ids.items()}

    # -- Jacobians ----------------------------------------------------------------------
    def _frame_jacobian(self, angles: np.ndarray, frame_id: int) -> np.ndarray:
        q = self.q_from_angles(angles)
        pin = self._pin
        pin.computeJointJacobians(self._model, self._data, q)
        pin.updateFramePlacements(self._model, self._data)
        J = pin.getFrameJacobian(self._model, self._data, frame_id, pin.LOCAL_WORLD_ALIGNED)
        return J[:, self._v_index]  # suite column order

    def tip_jacobian(self, finger: str, angles: Sequence[float] | np.ndarray) -> np.ndarray:
        """(3, 14) linear Jacobian of a fingertip, palm frame, m/rad, suite column order."""
        self._load_pinocchio()
        fid = self._tip_ids[self.config.finger_names.index(finger)]
        return self._frame_jacobian(np.asarray(angles, dtype=float), fid)[:3]

    def point_jacobian(self, link: str, point: Sequence[float], angles: Sequence[float] | np.ndarray) -> np.ndarray:
        """(3, 14) linear Jacobian of a point fixed to a link (given in the palm frame).

        v_p = v_o + omega x (p - o)  =>  J_p = J_v - [p - o]_x J_omega.
        """
        self._load_pinocchio()
        J = self._frame_jacobian(np.asarray(angles, dtype=float), self._link_ids[link])
        r = np.asarray(point, dtype=float) - self._data.oMf[self._link_ids[link]].translation
        return J[:3] - self._pin.skew(r) @ J[3:]

    def finger_of_link(self, link: str) -> str:
        """The finger a link belongs to (``palm`` for the palm)."""
        return self._finger_of_link.get(link, "palm")

    def fold_jacobian(self, finger: str, angles: Sequence[float] | np.ndarray, link: str | None = None,
                      point: Sequence[float] | None = None) -> np.ndarray:
        """(3,) velocity of a finger point per unit fold, m: ``J_i dtheta/ds``.

        Without ``link``/``point`` this is the fingertip's; otherwise the given point
        fixed to ``link`` (palm frame). Only the finger's own columns contribute. Computed
        on the finger's planar chain (no Pinocchio; the tree's general chain for a finger that
        is not planar): ``v = sum_k (dtheta_k/ds) w_k x (p - o_k)``.
        """
        a = self._angle_vector(angles).tolist()
        if link is None:
            chain = self.planar_chains.get(finger)
            if chain is not None and chain.tip_X is not None:
                th = a[self._slices[finger]]
                frames, point = chain.joint_frames(th, chain.n - 1), chain.tip_position(th)
            else:
                frames, point, _ = self.tree.joint_frames(self.tip_frames[self.config.finger_names.index(finger)],
                                                          dict(zip(self.joint_names, a)))
        else:
            frames = self._frames(link, a)
        return np.array(point_velocity(frames, point, self._fold_rates[finger]))

    def _frames(self, link: str, a: list[float]) -> list:
        """``(name, o, w)`` along the chain to ``link`` at suite-order angles ``a`` (rad)."""
        finger = self._finger_of_link[link]
        chain = self.planar_chains.get(finger)
        if chain is not None:
            return chain.joint_frames(a[self._slices[finger]], self._link_index[link])
        return self.tree.joint_frames(link, dict(zip(self.joint_names, a)), pose=False)[0]

    def fold_jacobians(self, links: Sequence[str], points: np.ndarray, angles: Sequence[float] | np.ndarray) -> np.ndarray:
        """(k, 3): :meth:`fold_jacobian` of each point fixed to its link (zero on the palm)."""
        a = self._angle_vector(angles).tolist()
        out = np.zeros((len(links), 3))
        frames: dict[str, list] = {}  # per link: contacts on one link share its chain
        for c, link in enumerate(links):
            finger = self._finger_of_link.get(link)
            if finger is not None:
                fr = frames.get(link)
                if fr is None:
                    fr = frames[link] = self._frames(link, a)
                out[c] = point_velocity(fr, points[c], self._fold_rates[finger])
        return out

    def joint_point_jacobians(self, links: Sequence[str], points: np.ndarray,
                              angles: Sequence[float] | np.ndarray) -> np.ndarray:
        """(k, 3, n) velocity of each point fixed to its link per radian of every joint, m/rad,
        suite joint order: ``w_j x (p - o_j)`` for the revolute joints on the link's chain, zero for
        the others (and on the palm). The tendon finger's statics (``J_j^T f``, issue 27)."""
        a = self._angle_vector(angles).tolist()
        out = np.zeros((len(links), 3, len(self.joint_names)))
        frames: dict[str, list] = {}
        for c, link in enumerate(links):
            if link not in self._finger_of_link:
                continue
            fr = frames.get(link)
            if fr is None:
                fr = frames[link] = self._frames(link, a)
            for name, _, _ in fr:  # a unit rate of that joint alone
                out[c, :, self._name_to_suite[name]] = point_velocity(fr, points[c], {name: 1.0})
        return out

    def fold_angular_jacobians(self, links: Sequence[str], angles: Sequence[float] | np.ndarray) -> np.ndarray:
        """(k, 3): angular velocity of each link per unit fold of its finger, rad, palm frame
        (zero on the palm): ``w_s = J_omega dtheta/ds = sum_k (dtheta_k/ds) w_k`` over the
        link's revolute joints (unit axes w_k, palm frame). Used by the soft-finger torsion
        term of the cable balance (``grasp.cable_tension``)."""
        a = self._angle_vector(angles).tolist()
        out = np.zeros((len(links), 3))
        rows: dict[str, np.ndarray] = {}
        for c, link in enumerate(links):
            finger = self._finger_of_link.get(link)
            if finger is None:
                continue
            if link not in rows:
                rates = self._fold_rates[finger]
                rows[link] = sum((rates.get(name, 0.0) * np.asarray(w) for name, _o, w in self._frames(link, a)), np.zeros(3))
            out[c] = rows[link]
        return out

    def _angle_vector(self, angles) -> np.ndarray:
        a = np.asarray(angles, dtype=float)
        if a.shape != (self.n_joints,):
            raise JointStateError(f"expected {self.n_joints} joint angles, got shape {a.shape}")
        return a
