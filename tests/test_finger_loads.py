"""The per-finger normal force and tension: one definition (grasp.finger_wrenches), every user.

A finger touching with two links: its normal force is the magnitude of the vector sum of the
links' normal forces, ``|sum_c f_n,c n_c|`` (not the sum of the scalars), the same number in
the verdict's key-values, ``GraspResult.to_dict``, the batch rows, ``handgrasp evaluate``'s
table and the Rerun plot.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from handgrasp_ros.batch import row_from_evaluation
from handgrasp_ros.cli.evaluate import format_table
from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.evaluation import evaluate_grasp
from handgrasp_ros.grasp.finger_wrenches import finger_loads, finger_normal_forces
from handgrasp_ros.objects.spec import load_object
from handgrasp_ros.settings import GraspSettings

#: A box the ring finger touches with its middle and distal links (normals ~33 deg apart),
#: found by a random search of presentations; it holds within the limit.
TWO_LINK_BOX = {"shape": "box", "size": [0.0509, 0.0223, 0.0530], "mass": 0.1,
                "position": [0.04933, 0.02615, -0.06661], "orientation_rpy": [0.28434, -1.74536, 1.27076]}


def _c(normal, finger: str, link: str) -> Contact:
    n = np.asarray(normal, dtype=float)
    return Contact(point=np.zeros(3), normal=n / np.linalg.norm(n), finger=finger, link=link)


def test_normal_force_closed_form():
    """Closed forms: two links 36.87 deg apart, two links pressing opposite faces, one contact."""
    n1, n2 = np.array([0.0, 0.0, 1.0]), np.array([0.6, 0.0, 0.8])
    contacts = [_c(n1, "index", "index_middle"), _c(n2, "index", "index_distal"),
                _c(n1, "ring", "ring_middle"), _c(-n1, "ring", "ring_distal"),
                _c(n2, "thumb", "thumb_distal"), _c([0, 0, -1], "palm", "palm")]
    # normal parts 3 N and 2 N plus friction orthogonal to each normal (left out of the normal force)
    forces = [3 * n1 + [1.0, 0.0, 0.0], 2 * n2 + [0.0, 1.0, 0.0],
              2 * n1, -2 * n1, 4 * n2 + [0.8, 0.0, -0.6], [0.0, 0.0, -1.5]]
    got = finger_normal_forces(contacts, forces)
    # |3 (0, 0, 1) + 2 (0.6, 0, 0.8)| = |(1.2, 0, 4.6)| = sqrt(22.6), not 3 + 2 = 5
    assert got["index"] == pytest.approx(math.sqrt(22.6), rel=1e-12)
    assert got["ring"] == pytest.approx(0.0, abs=1e-12)  # the pushes cancel: no net squeeze
    assert got["thumb"] == pytest.approx(4.0, rel=1e-12)  # one contact: f_n
    assert got["palm"] == pytest.approx(1.5, rel=1e-12)
    assert set(got) == {"index", "ring", "thumb", "palm"}
    # a pulling contact force (f . n < 0) adds no normal force
    assert finger_normal_forces([contacts[0]], [-n1]) == {"index": 0.0}


@pytest.fixture(scope="module")
def two_link(kin):
    settings = GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="weak")
    ev = evaluate_grasp(kin, load_object(TWO_LINK_BOX), settings)
    r = ev.result
    ring = [(c, cf) for c, cf in zip(r.contacts, r.forces) if c.finger == "ring"]
    assert r.holds and {c.link for c, _ in ring} == {"ring_middle", "ring_distal"}, r.reason
    assert all(cf.normal_N > 0.1 for _, cf in ring)
    # independent of the module: each contact's normal part from its total force and normal
    vec = sum(float(np.dot(cf.force_N, c.normal)) * np.asarray(c.normal) for c, cf in ring)
    expected = float(np.linalg.norm(vec))
    scalar_sum = sum(cf.normal_N for _, cf in ring)
    assert scalar_sum - expected > 0.01  # the two definitions differ on this grasp
    return ev, expected


def test_two_link_finger_one_number_everywhere(two_link):
    from std_msgs.msg import Header

    from handgrasp_ros.ros.grasp_msgs import verdict_msg

    ev, expected = two_link
    r = ev.result
    normal, tension = finger_loads(r)
    assert normal["ring"] == pytest.approx(expected, rel=1e-9)
    assert tension == pytest.approx(r.tension.tensions_N, rel=1e-12)
    kv = {k.key: k.value for k in verdict_msg(r, Header(), "box", 0.1, 0.0).status[0].values}
    assert float(kv["normal_force_ring_N"]) == pytest.approx(expected, rel=1e-8)
    assert float(kv["cable_tension_ring_N"]) == pytest.approx(r.tension.tensions_N["ring"], rel=1e-8)
    d = r.to_dict()
    assert d["normal_forces_N"]["ring"] == pytest.approx(expected, rel=1e-9)
    assert row_from_evaluation(ev, TWO_LINK_BOX)["normal_force_ring_N"] == pytest.approx(expected, rel=1e-9)
    ring_line = next(line for line in format_table(ev.to_dict()).splitlines() if line.startswith("ring "))
    assert f"{expected:9.3f}" in ring_line


def test_two_link_finger_rerun_plot(two_link, kin, tmp_path):
    pytest.importorskip("rerun")
    pytest.importorskip("datafusion")
    from handgrasp_ros.viz import GraspRecorder, Nanos, read_rrd, rows

    ev, expected = two_link
    path = tmp_path / "two_link.rrd"
    t = Nanos(1_700_000_000_000_000_000)
    with GraspRecorder(kin.config, save=path, kinematics=kin) as rec:
        rec.log_grasp(t, ev.result.contacts, ev.result)
    got = dict(rows(read_rrd(path), "plots/normal_force/ring", "Scalars", "scalars"))[int(t)]
    assert got[0] == pytest.approx(expected, rel=1e-6)
