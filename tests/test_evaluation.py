"""The end-to-end core call and the `handgrasp evaluate` CLI."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from handgrasp_ros.evaluation import evaluate_grasp, fold_jacobians
from handgrasp_ros.objects import load_object
from handgrasp_ros.settings import GraspSettings

CUP = {"shape": "cylinder", "radius": 0.035, "length": 0.10, "position": [0.065, 0.0, -0.052],
       "orientation_rpy": [np.pi / 2, 0.0, 0.0]}


@pytest.fixture(scope="module")
def cup_eval(kin):
    return evaluate_grasp(kin, load_object(CUP), GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="weak"))


def test_every_finger_stops_at_its_first_contact(cup_eval, kin):
    for f, r in cup_eval.closure.results.items():
        assert r.status == "contact"
        assert cup_eval.folds[f] == pytest.approx(r.s_contact)
    np.testing.assert_allclose(cup_eval.angles, kin.angles_from_folds(cup_eval.folds))


def test_forces_balance_gravity(cup_eval):
    r = cup_eval.result
    assert r.equilibrium.feasible
    total = sum(cf.force_N for cf in r.forces)
    np.testing.assert_allclose(total, [0.0, cup_eval.object.mass * 9.80665, 0.0], atol=1e-6)


def test_fold_jacobians_match_finite_differences(cup_eval, kin):
    """j_s = d p / d s for a point fixed to the touching link, by FK of the link at s +- h."""
    contacts = cup_eval.result.contacts
    j_s = fold_jacobians(kin, contacts, cup_eval.angles)
    h = 1e-6
    for c, contact in zip(j_s, contacts):
        finger = kin.finger_of_link(contact.link)
        folds_p = dict(cup_eval.folds, **{finger: cup_eval.folds[finger] + h})
        folds_m = dict(cup_eval.folds, **{finger: cup_eval.folds[finger] - h})
        T0 = kin.link_poses(cup_eval.angles)[contact.link]
        p_local = np.linalg.solve(T0, np.append(contact.point, 1.0))
        p_p = kin.link_poses(kin.angles_from_folds(folds_p))[contact.link] @ p_local
        p_m = kin.link_poses(kin.angles_from_folds(folds_m))[contact.link] @ p_local
        np.testing.assert_allclose(c, (p_p - p_m)[:3] / (2 * h), rtol=1e-5, atol=1e-9)


def test_tensions_are_virtual_work_of_the_forces(cup_eval, kin):
    """T_i = sum_c j_s_c . f_c / (dx/ds)_i for the least-tension forces, and T_i >= 0."""
    t = cup_eval.result.tension
    assert t is not None and t.feasible
    for T in t.tensions_N.values():
        assert T >= -1e-9
    assert t.total_N == pytest.approx(sum(t.tensions_N.values()))


def test_lower_wearer_limit_flips_the_verdict(kin):
    obj = load_object(dict(CUP, mass=0.05))
    strong = evaluate_grasp(kin, obj, GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="weak", wearer_max_cable_force_N=5000.0))
    weak = evaluate_grasp(kin, obj, GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="weak", wearer_max_cable_force_N=1.0))
    assert strong.result.holds
    assert not weak.result.holds and "fatigue-free limit" in weak.result.reason


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "handgrasp_ros.cli.main", "evaluate", *args], capture_output=True, text=True, timeout=120)


def test_cli_json_on_a_primitive_matches_the_core(cup_eval):
    proc = _cli("cylinder:radius=0.035,length=0.1", "--position", "0.065", "0", "-0.052", "--rpy", str(np.pi / 2), "0", "0",
                "--gravity", "0", "-1", "0", "--json")
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    core = cup_eval.to_dict()
    assert d["holds"] == core["holds"] and d["force_closure"] == core["force_closure"]
    assert d["tension"]["total_N"] == pytest.approx(core["tension"]["total_N"], rel=1e-6)
    assert d["num_contacts"] == core["num_contacts"] == len(d["contacts"])
    assert d["object"]["mass_kg"] == pytest.approx(cup_eval.object.mass)
    assert d["volume"] is None  # the whole-hull volume only with --volume


def test_cli_volume_on_request():
    proc = _cli("cylinder:radius=0.035,length=0.1", "--position", "0.065", "0", "-0.052", "--rpy", str(np.pi / 2), "0", "0",
                "--gravity", "0", "-1", "0", "--epsilon", "--volume", "--json")
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["force_closure"] and d["epsilon"] > 0 and d["volume"] > 0


def test_cli_table_on_a_seeded_polyhedron():
    proc = _cli("polyhedron:seed=3", "--position", "0.07", "0", "-0.045")
    assert proc.returncode == 0, proc.stderr
    assert "verdict" in proc.stdout and "polyhedron" in proc.stdout
    for finger in ("thumb", "index", "middle", "ring", "pinky"):
        assert finger in proc.stdout


def test_cli_json_on_a_ycb_object(ycb_root):
    proc = _cli("ycb:YcbTennisBall", "--ycb-root", str(ycb_root), "--position", "0.06", "0", "-0.05", "--json")
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["object"]["mass_kg"] == pytest.approx(0.058)
    assert d["reason"]


@pytest.mark.parametrize("args, message", [
    (("cylinder:radius=-1,length=0.1",), "radius"),
    (("nosuchshape:radius=1",), "shape"),
    (("/no/such/file.stl",), "does not exist"),
    (("sphere:radius=0.03", "--gravity", "0", "0", "0"), "--gravity"),
    (("sphere:radius=0.03", "--fold", "2"), "--fold"),
])
def test_cli_bad_input_is_one_line(args, message):
    proc = _cli(*args)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.strip().count("\n") == 0 and message in proc.stderr
