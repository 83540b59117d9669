"""Soft-finger torsion in the cable balance (issue 13 item 4).

References computed independently of the code under test: the link's angular velocity per
unit fold by central finite differences of its rotation from Pinocchio's forward kinematics
(``link_poses``; the code under test uses the URDF joint chain), and the fold torque by
finite-difference virtual work ``f . dp + m_n n . dtheta`` of the reported contact forces.
"""

from __future__ import annotations

import numpy as np
import pytest

from handgrasp_ros.evaluation import cable_excursion_per_fold, evaluate_grasp
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.spec import load_object, parse_object_string
from handgrasp_ros.settings import GraspSettings

H = 1e-6


@pytest.fixture(scope="module")
def kin():
    return HandKinematics(load_hand_config(None))


def _rotvec(R: np.ndarray) -> np.ndarray:
    """Rotation vector of a small rotation R (log map)."""
    c = np.clip((np.trace(R) - 1) / 2, -1, 1)
    a = np.arccos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    return v if a < 1e-12 else v * a / np.sin(a)


def _fd(kin, folds: dict, finger: str, link: str, point: np.ndarray):
    """Central differences along the finger's fold: (dp/ds of the point fixed to link, dtheta/ds)."""
    out = []
    for sgn in (1, -1):
        f = dict(folds)
        f[finger] = folds[finger] + sgn * H
        out.append(kin.link_poses(kin.angles_from_folds(f))[link])
    T0 = kin.link_poses(kin.angles_from_folds(folds))[link]
    local = np.linalg.solve(T0, np.append(point, 1.0))
    dp = (out[0] @ local - out[1] @ local)[:3] / (2 * H)
    dth = _rotvec(out[0][:3, :3] @ out[1][:3, :3].T) / (2 * H)
    return dp, dth


def test_fold_angular_jacobians_match_finite_differences(kin):
    rng = np.random.default_rng(11)
    links = [ln for ln in kin.link_poses(kin.angles_from_folds(0.5)) if ln != "palm"]
    for _ in range(5):
        folds = {f.name: float(rng.uniform(0.1, 0.9)) for f in kin.config.fingers}
        angles = kin.angles_from_folds(folds)
        W = kin.fold_angular_jacobians(links + ["palm"], angles)
        np.testing.assert_array_equal(W[-1], 0.0)
        for i, ln in enumerate(links):
            finger = kin.finger_of_link(ln)
            _, dth = _fd(kin, folds, finger, ln, np.zeros(3))
            np.testing.assert_allclose(W[i], dth, atol=1e-6 * max(1.0, np.linalg.norm(dth)))


def _sphere(kin, model="soft_finger"):
    spec = parse_object_string("sphere:radius=0.03")
    spec["position"] = [0.065, 0.0, -0.055]
    return evaluate_grasp(kin, load_object(spec), GraspSettings(gravity_direction=(0, -1, 0), model=model))


def test_soft_finger_tension_is_the_virtual_work_of_force_and_torsion(kin):
    ev = _sphere(kin)
    r = ev.result
    t = r.tension
    assert r.model == "soft_finger" and t.feasible
    dx = cable_excursion_per_fold(kin)
    eq = t.equilibrium
    tau = {f: 0.0 for f in t.fingers}
    torsion_work = 0.0
    for c, ct in enumerate(r.contacts):
        if ct.finger == "palm":
            continue
        dp, dth = _fd(kin, ev.folds, ct.finger, ct.link, np.asarray(ct.point))
        n = np.asarray(ct.normal) / np.linalg.norm(ct.normal)
        w_tor = float(eq.torsion_moments[c] * (n @ dth))
        tau[ct.finger] += float(eq.forces[c] @ dp) + w_tor
        torsion_work += abs(w_tor)
    assert torsion_work > 1e-3  # the torsion does work here: the test sees the term
    for f in t.fingers:
        assert t.tensions_N[f] == pytest.approx(max(tau[f], 0.0) / dx[f], rel=1e-5, abs=1e-6), f


def test_issue_example_pinky_tension_drops_with_torsion(kin):
    # issue 13: soft-finger sphere at (0.065, 0, -0.055), gravity (0, -1, 0): pinky 7.10 -> 6.42 N on
    # the icosphere the sphere used to be; on the analytic sphere 7.05 -> 6.35 N (the same ~10 %)
    r = _sphere(kin).result
    assert r.tension.tensions_N["pinky"] == pytest.approx(6.35, abs=0.01)
    # without the torsion term (omega_s left out) the balance gives the old 7.10 N
    from handgrasp_ros.evaluation import cable_excursion_per_fold as cx
    from handgrasp_ros.evaluation import fold_jacobians
    from handgrasp_ros.grasp import analyse_grasp

    ev = _sphere(kin)
    obj = ev.object
    r0 = analyse_grasp(ev.result.contacts, obj.centroid_palm, obj.mass, j_s=fold_jacobians(kin, ev.result.contacts, ev.angles),
                       dx_ds=cx(kin), gravity_direction=(0, -1, 0), mu=0.5, model="soft_finger",
                       characteristic_length=obj.characteristic_length)
    assert r0.tension.tensions_N["pinky"] == pytest.approx(7.05, abs=0.01)
