"""Reference IK: Pinocchio damped least squares on one finger of the 14-DOF hand.

The independent comparison for :mod:`handgrasp_ros.kinematics.fabrik` (tests, benchmark).
Each step computes the fingertip Jacobian of the full model (palm frame, m/rad) with
Pinocchio, keeps only the finger's columns ``J`` (3 x n), and takes
``dtheta = J^T (J J^T + lambda^2 I)^-1 (p_target - p_tip)``, then clamps theta to the URDF
limits. The same :class:`~handgrasp_ros.kinematics.fabrik.IKResult` is returned; its
``residual`` is measured to the target projected on the finger plane (DLS itself minimises
the 3-D distance, whose minimiser for a planar finger is the same point).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.kinematics.fabrik import PROJECTION_EPS, IKResult, finger_chains
from handgrasp_ros.kinematics.model import HandKinematics


class DlsSolver:
    """Damped least squares IK with Pinocchio.

    Args:
        kin: the hand model (14-DOF, no mimic).
        tolerance: tip distance that counts as reached, m.
        max_iterations: cap on DLS steps.
        damping: lambda, m (the damping of ``J J^T + lambda^2 I``).
        max_step: largest joint change per step, rad.
    """

    def __init__(self, kin: HandKinematics | None = None, tolerance: float = 1e-4, max_iterations: int = 200,
                 damping: float = 1e-3, max_step: float = 0.3) -> None:
        self.kin = kin if kin is not None else HandKinematics()
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.damping = float(damping)
        self.max_step = float(max_step)
        model = self.kin.model
        self._model, self._data = model, model.createData()
        #: finger -> its planar FABRIK view (the plane of its residual); declined: finger -> why it has none
        self.chains, self.declined = finger_chains(self.kin.config, {**self.kin.not_planar, **self.kin.planar_chains})
        self._finger = {}
        for f in self.kin.config.fingers:
            iq = np.array([model.joints[model.getJointId(j)].idx_q for j in f.joint_names])
            iv = np.array([model.joints[model.getJointId(j)].idx_v for j in f.joint_names])
            self._finger[f.name] = (iq, iv, model.getFrameId(f.tip_frame))

    def solve(self, finger: str, target: Sequence[float], seed: Sequence[float] | None = None) -> IKResult:
        """Joint angles of ``finger`` (rad) putting its tip at ``target`` (palm frame, m).

        Starts from ``seed`` or the middle of the joint limits.
        """
        if finger not in self._finger:
            raise HandgraspError(f"unknown finger '{finger}'")
        if finger in self.declined:
            raise HandgraspError(self.declined[finger])
        c = self.chains[finger]
        iq, iv, fid = self._finger[finger]
        lo, hi = np.asarray(c.lo), np.asarray(c.hi)
        p_t = np.asarray(target, dtype=float)
        tu, tw, y = c.to_plane(p_t)
        theta = np.clip(np.asarray(seed, dtype=float), lo, hi) if seed is not None else 0.5 * (lo + hi)
        q = pin.neutral(self._model)
        model, data = self._model, self._data
        lam2 = self.damping ** 2
        tol = self.tolerance
        it = 0
        while True:
            q[iq] = theta
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            p = data.oMf[fid].translation
            # in-plane error: the off-plane part of the target cannot be reached by a planar finger
            u, w, _ = c.to_plane(p)
            if math.hypot(u - tu, w - tw) <= tol or it >= self.max_iterations:
                break
            it += 1
            e = p_t - p
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3, iv]
            dtheta = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(3), e)
            m = float(np.abs(dtheta).max())
            if m > self.max_step:
                dtheta *= self.max_step / m
            theta = np.clip(theta + dtheta, lo, hi)
        th = tuple(float(x) for x in theta)
        u, w = c.tip_plane(th)
        err = math.hypot(u - tu, w - tw)
        off = abs(y)
        return IKResult(angles=th, tip=c.to_palm(u, w), residual=err, iterations=it, reachable=err <= tol,
                        projected=off > PROJECTION_EPS, off_plane_distance=off, finger=finger)
