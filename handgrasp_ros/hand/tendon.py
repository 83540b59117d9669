"""The finger as printed: one tendon over every joint, elastic return cords on the back.

A printed Raptor finger is a string anchored at the fingertip and run over each joint, with
elastic cords that open it (Birglen, Laliberte & Gosselin 2008, *Underactuated Robotic Hands*).
Per joint ``j`` of a finger: the tendon's moment arm ``r_j`` (m) and the return spring's
stiffness ``k_j`` (N m/rad) about the open hand (``theta_j = 0``). The tendon's excursion is

    x = sum_j r_j theta_j                                                  (m)

and with tension ``T`` a joint whose distal links touch nothing balances its own torque,

    r_j T = k_j theta_j      so      theta_j = (r_j / k_j) T,

whatever the other joints do. A free finger (no contact) therefore closes along the straight line
``theta_j / theta_1 = (r_j / k_j) / (r_1 / k_1)``: the cam of Hwang 2025 (``theta_pip = 0.75
theta_mcp``, ``theta_dip = 0.70 theta_pip``) exactly when ``r_j / k_j`` is proportional to the
cam's ``dtheta_j/ds``. :func:`cam_tendon` derives such a tendon from a finger's cam: equal moment
arms ``r = x_full / sum_j dtheta_j/ds`` (the full fold pulls the finger's ``cable_excursion``) and
``k_j = r T_full / (dtheta_j/ds)`` (the free finger is at the full fold, ``s = 1``, when the tendon
pulls ``T_full``, the return cords' tension there). :func:`check_reproduces_cam` refuses a tendon
that cannot reproduce the cam. SI units; core (no rclpy).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from handgrasp_ros.exceptions import ConfigError

#: The return cords' tension at the full fold of a free finger, N (a Raptor's elastics are light:
#: a few newtons close a finger, against the ~40 N a wearer pulls without fatigue).
RETURN_TENSION_N: float = 2.0
#: Relative tolerance of the cam a tendon must reproduce.
CAM_TOL: float = 1e-9


@dataclass(frozen=True)
class TendonModel:
    """One finger's tendon (module doc).

    Attributes:
        moment_arms_m: ``r_j`` per joint, proximal first, m.
        stiffness_Nm_per_rad: ``k_j`` per joint (return cords about ``theta_j = 0``), N m/rad.
    """

    moment_arms_m: tuple[float, ...]
    stiffness_Nm_per_rad: tuple[float, ...]

    @property
    def r(self) -> np.ndarray:
        return np.asarray(self.moment_arms_m, dtype=float)

    @property
    def k(self) -> np.ndarray:
        return np.asarray(self.stiffness_Nm_per_rad, dtype=float)

    @property
    def compliance(self) -> np.ndarray:
        """``r_j / k_j``: each free joint's angle per newton of tendon tension, rad/N."""
        return self.r / self.k

    def excursion(self, theta: Sequence[float]) -> float:
        """``x = sum_j r_j theta_j``, m."""
        return float(self.r @ np.asarray(theta, dtype=float))

    def free_angles(self, tension_N: float) -> np.ndarray:
        """The free finger's joint angles at tendon tension ``T``: ``theta_j = r_j T / k_j``, rad."""
        return self.compliance * float(tension_N)

    def free_tension(self, excursion_m: float) -> float:
        """The tension at which a free finger has pulled ``x``: ``T = x / sum_j r_j^2 / k_j``, N."""
        return float(excursion_m) / float(self.r @ self.compliance)

    def joint_torques(self, theta: Sequence[float], tension_N: float) -> np.ndarray:
        """Each joint's closing torque ``r_j T - k_j theta_j``, N m: what its links' contacts must
        resist (``J_j^T f``) for the finger to stay at ``theta``."""
        return self.r * float(tension_N) - self.k * np.asarray(theta, dtype=float)


def cam_tendon(joint_per_fold: Sequence[float], cable_excursion_m: float,
               return_tension_N: float = RETURN_TENSION_N) -> TendonModel:
    """The tendon whose free closing is the cam ``theta_j = (dtheta_j/ds) s`` with the full fold at
    excursion ``cable_excursion_m`` and tension ``return_tension_N`` (module doc)."""
    a = np.asarray(joint_per_fold, dtype=float)
    r = float(cable_excursion_m) / float(a.sum())
    k = r * float(return_tension_N) / a
    return TendonModel(tuple(float(r) for _ in a), tuple(float(v) for v in k))


def check_reproduces_cam(tendon: TendonModel, joint_per_fold: Sequence[float], cable_excursion_m: float,
                         field: str) -> None:
    """ConfigError naming ``field`` unless the tendon's free closing is the cam (joint ratios to
    :data:`CAM_TOL`) and its full fold pulls ``cable_excursion_m``."""
    a = np.asarray(joint_per_fold, dtype=float)
    c = tendon.compliance
    if c.shape != a.shape:
        raise ConfigError(f"field '{field}' must give one value per joint ({a.size}), got {c.size}")
    want, got = a[1:] / a[:-1], c[1:] / c[:-1]
    for j, (w, g) in enumerate(zip(want, got)):
        if abs(g - w) > CAM_TOL * abs(w):
            raise ConfigError(
                f"field '{field}': the free closing turns joint {j + 1} {g:.9g} times joint {j}, the cam "
                f"{w:.9g} (r_j / k_j must be proportional to the cam's dtheta_j/ds)")
    x_full = tendon.excursion(a)
    if abs(x_full - cable_excursion_m) > CAM_TOL * cable_excursion_m:
        raise ConfigError(
            f"field '{field}': the full fold pulls {x_full:.9g} m of tendon (sum_j r_j dtheta_j/ds), the "
            f"finger's cable_excursion is {cable_excursion_m:.9g} m")
