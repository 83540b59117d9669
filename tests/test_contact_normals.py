"""Contact normals at edges and vertices: the capsule's surface normal (the direction between
the link's and the object's nearest points), checked against nearest points computed here
independently (tests/geometry_helpers.py), in the compiled and the Python search alike."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from geometry_helpers import capsule_axis, normal_in_cone, segment_mesh_nearest

from handgrasp_ros.cli.main import main as cli_main
from handgrasp_ros.contacts import CONTACT, FirstContactSolver, surface
from handgrasp_ros.objects import random_polyhedron

#: held-out objects: seeds and placements not used by the other first-contact tests
CASES = [(seed, 12 + seed % 7, (0.025 + 0.01 * (seed % 3), 0.02 + 0.01 * (seed % 4), 0.02),
          (0.06 + 0.01 * (seed % 4), 0.01 * (seed % 3 - 1), -0.04 - 0.01 * (seed % 2))) for seed in range(500, 540)]


def _angle(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))


def _stopped_contacts(solver, compiled: bool):
    """Per held-out object, per accepted finger: (object, result, joint angles by name)."""
    saved = surface._geometry
    solver.compiled = compiled
    if not compiled:
        surface._geometry = None
    try:
        for seed, n, scale, offset in CASES:
            obj = random_polyhedron(seed, n, scale, offset=offset)
            hc = solver.close_hand(obj)
            for name, r in hc.results.items():
                if r.status == CONTACT:
                    f = solver.fingers[name]
                    yield obj, r, {j.name: float(a) for j, a in zip(f.joints, r.angles)}
    finally:
        solver.compiled = True
        surface._geometry = saved


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_edge_and_vertex_normals_are_the_capsule_normal(kin, compiled):
    """At every edge or vertex contact of a stopped finger the reported normal is the
    direction from the capsule axis' nearest point to the object's nearest point (exact
    segment-vs-polyhedron nearest points), within 1e-6 rad, and lies in the object's normal
    cone; at face contacts it is the face normal (the same direction)."""
    solver = FirstContactSolver(kin)
    counts = {"face": 0, "edge": 0, "vertex": 0}
    worst = 0.0
    for obj, r, angles in _stopped_contacts(solver, compiled):
        part = obj.parts_in_palm()[0]
        for c in r.contacts:
            counts[c.feature] += 1
            e0, e1, radius = capsule_axis(solver.hand, c.link, angles)
            pa, po = segment_mesh_nearest(e0, e1, part.triangles)
            assert np.linalg.norm(po - pa) - radius <= solver.margin + 1e-12
            assert np.linalg.norm(c.point - po) < 1e-7  # the same nearest point
            ref = (po - pa) / np.linalg.norm(po - pa)
            if c.feature != "face":
                worst = max(worst, _angle(c.normal, ref))
                assert _angle(c.normal, ref) < 1e-6, (c, ref)
            else:  # a face contact's normal is the face's, and the capsule normal there too
                assert _angle(c.normal, ref) < 1e-6
            assert normal_in_cone(part, c.point, c.normal)
    assert counts["edge"] + counts["vertex"] >= 20, counts  # the check is not vacuous
    print(f"{counts}; worst edge/vertex angle {worst:.2e} rad")


def test_edge_normal_differs_from_the_face_average(kin):
    """Removing the feature (the mean of the adjacent faces' normals) would fail the check
    above: on these objects the mean is far from the capsule normal at some edge contacts."""
    from handgrasp_ros.contacts.surface import nearest_surface_point

    solver = FirstContactSolver(kin)
    off = []
    for obj, r, _angles in _stopped_contacts(solver, True):
        part = obj.parts_in_palm()[0]
        for c in r.contacts:
            if c.feature != "face":
                mean = nearest_surface_point(c.point, np.asarray(part.triangles), np.asarray(part.face_normals))
                off.append(_angle(mean.inward_normal, c.normal))
    assert max(off) > math.radians(10.0), max(off)


def test_seed_21_grasp_holds(capsys):
    """The grasp of issue 13: with the capsule normals as cone axes it holds (the pinky's
    normal now gives j_s . n > 0 as its link moves into the object)."""
    rc = cli_main(["evaluate", "polyhedron:seed=21,scale=0.03x0.045x0.03", "--position", "0.05", "0", "-0.05",
                   "--gravity", "0", "-1", "0", "--stability", "weak", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert d["holds"] is True and d["reason_code"] == "ok", d["reason"]
    assert rc == 0
    feats = {c["link"]: c["feature"] for c in d["contacts"]}
    assert feats.get("pinky_distal") == "edge"
