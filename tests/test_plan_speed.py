"""Every object kind plans fast (issue 28, item 4): analytic primitives build no mesh planes,
a plan computes the object's hull widths once, a large mesh is searched on a collision proxy
and its kept candidates are judged on the full mesh, a plan can be stopped (core and CLI)."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from handgrasp_ros.contacts import contact_query
from handgrasp_ros.contacts.surface import mesh_planes, triangle_bounds
from handgrasp_ros.evaluation import GraspSettings, evaluate_grasp
from handgrasp_ros.objects import box, capsule, cylinder, load_object, pose_from_position_rpy, random_polyhedron, sphere
from handgrasp_ros.objects.mesh_file import from_arrays
from handgrasp_ros.objects.proxy import PROXY_TRIANGLES, collision_proxy
from handgrasp_ros.planning import PlanOptions, plan_grasps
from handgrasp_ros.planning import geometry as plan_geometry
from tests.conftest import REPO

THUMB_UP = GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="weak")  # the search's own verdict
BOX = {"shape": "box", "size": [0.05, 0.09, 0.05], "density": 1000.0}


def _closed_form(obj, x):
    """The nearest surface point of a primitive to its surface point ``x`` (palm frame) and the
    inward normal there, written from its parameters and pose alone."""
    T = obj.pose
    c, a = T[:3, 3], T[:3, 2]
    r = obj.params["radius"]
    h = 0.0 if obj.kind == "sphere" else 0.5 * obj.params["length"]
    z = float((x - c) @ a)
    if obj.kind == "cylinder" and abs(abs(z) - h) < 1e-9:  # a cap (the rims are edges: no one normal)
        return x, -math.copysign(1.0, z) * a
    q = c + max(-h, min(h, z)) * a
    u = (x - q) / np.linalg.norm(x - q)
    return q + r * u, -u


@pytest.mark.parametrize("kind", ["sphere", "capsule", "cylinder"])
def test_primitives_build_no_mesh_planes_and_their_contacts_are_the_closed_form(kin, kind, monkeypatch):
    calls = []
    monkeypatch.setattr(contact_query, "mesh_planes", lambda *a: calls.append(1) or mesh_planes(*a))
    rng = np.random.default_rng(28)
    make = {"sphere": lambda p: sphere(0.03, pose=p), "capsule": lambda p: capsule(0.02, 0.05, pose=p),
            "cylinder": lambda p: cylinder(0.025, 0.07, pose=p)}[kind]
    contacts = 0
    for _ in range(8):
        pose = pose_from_position_rpy(rng.uniform([0.05, -0.01, -0.07], [0.08, 0.02, -0.045]),
                                      rng.uniform(-math.pi, math.pi, 3))
        obj = make(pose)
        ev = evaluate_grasp(kin, obj, THUMB_UP)
        for c in ev.result.contacts:
            if c.feature != "face":
                continue
            x, n = _closed_form(obj, np.asarray(c.point))
            assert np.linalg.norm(x - c.point) < 1e-9
            assert np.allclose(c.normal, n, atol=1e-9)
            contacts += 1
    assert contacts >= 8
    assert calls == []  # the tessellation's planes were rebuilt for every pose before


def _rebuild_every_pose(original):
    """``ContactScene.set_object_pose`` as it was: every part's palm-frame triangles, face
    normals, triangle bounds and mesh planes (float tuples included) computed at once for every
    pose, from the formulas of the per-pose rebuild, not from the lazily derived properties."""

    def set_object_pose(self, pose):
        original(self, pose)
        T = np.asarray(pose, dtype=float)
        R, t = T[:3, :3], T[:3, 3]
        for part, mesh in zip(self.parts, self.obj.collision_parts):
            v = np.asarray(mesh.vertices) @ R.T + t
            tri = v[np.asarray(mesh.faces)]
            normals = np.asarray(mesh.face_normals) @ R.T
            bounds = triangle_bounds(tri)
            planes = mesh_planes(tri, normals, bounds)
            planes.triangles, planes.normals, planes.offset_list  # noqa: B018 (the eager tuples)
            part.__dict__.update(vertices=v, triangles=tri, normals=normals, bounds=bounds, planes=planes)
        if self.kernel_object is not None:
            self.kernel_object = contact_query.kernel_object(self.parts, self._leaves)

    return set_object_pose


def _outcome(ev) -> dict:
    r = ev.result
    return {"folds": ev.folds, "angles": np.asarray(ev.angles), "holds": r.holds, "code": r.reason_code.value,
            "tension": None if r.tension is None else r.tension.total_N,
            "contacts": [(c.finger, c.link, c.part, c.face, c.feature, np.asarray(c.point), np.asarray(c.normal),
                          c.depth) for c in r.contacts],
            "forces": [np.asarray(f.force_N) for f in r.forces]}


def _assert_same(a: dict, b: dict, where) -> None:
    assert a["holds"] == b["holds"] and a["code"] == b["code"], where
    assert a["folds"].keys() == b["folds"].keys(), where
    for k in a["folds"]:
        assert a["folds"][k] == pytest.approx(b["folds"][k], abs=1e-12), (where, k)
    assert np.allclose(a["angles"], b["angles"], rtol=0.0, atol=1e-12), where
    assert (a["tension"] is None) == (b["tension"] is None), where
    if a["tension"] is not None:
        assert a["tension"] == pytest.approx(b["tension"], rel=1e-9, abs=1e-12, nan_ok=True), where
    assert len(a["contacts"]) == len(b["contacts"]), where
    for ca, cb in zip(a["contacts"], b["contacts"]):
        assert ca[:5] == cb[:5], where
        assert np.allclose(ca[5], cb[5], rtol=0.0, atol=1e-12) and np.allclose(ca[6], cb[6], rtol=0.0, atol=1e-12)
        assert ca[7] == pytest.approx(cb[7], abs=1e-12), where
    for fa, fb in zip(a["forces"], b["forces"]):
        assert np.allclose(fa, fb, rtol=1e-9, atol=1e-9, equal_nan=True), where


@pytest.mark.parametrize("compiled", [True, False])
def test_contacts_and_verdicts_equal_the_per_pose_rebuild(kin, ycb_root, monkeypatch, compiled):
    """The lazily derived part geometry gives the same closures, contacts, forces, tensions and
    verdicts as rebuilding it for every pose, object kind by object kind, pose after pose on one
    reused scene (compiled search, and the pure-Python search that reads the float tuples)."""
    from handgrasp_ros.contacts import surface
    from handgrasp_ros.objects import load_ycb

    if not compiled:
        monkeypatch.setattr(surface, "_geometry", None)
    objects = [sphere(0.042, mass=0.15), capsule(0.022, 0.06, mass=0.15), cylinder(0.035, 0.1, mass=0.2),
               random_polyhedron(8114, 16, (0.03, 0.025, 0.02)), load_ycb(ycb_root / "YcbPear"), _torus()]
    rng = np.random.default_rng(2804)
    poses = [pose_from_position_rpy(rng.uniform([0.05, -0.01, -0.07], [0.08, 0.02, -0.045]),
                                    rng.uniform(-math.pi, math.pi, 3)) for _ in range(6)]
    if not compiled:
        objects, poses = objects[:4], poses[:3]  # the pure-Python search is ~10x slower
    fast = [[_outcome(evaluate_grasp(kin, o.with_pose(T), THUMB_UP)) for T in poses] for o in objects]
    monkeypatch.setattr(contact_query.ContactScene, "set_object_pose",
                        _rebuild_every_pose(contact_query.ContactScene.set_object_pose))
    contacts = holds = 0
    for o, row in zip(objects, fast):
        for i, (T, a) in enumerate(zip(poses, row)):
            b = _outcome(evaluate_grasp(kin, o.with_pose(T), THUMB_UP))
            _assert_same(a, b, (o.name, i))
            contacts += len(a["contacts"])
            holds += a["holds"]
    assert contacts >= 5 * len(objects) and holds >= 1  # the poses touch: the comparison compares something


def test_a_mesh_part_builds_its_planes_at_its_pose_and_only_when_touched(kin):
    from handgrasp_ros.contacts.search import FirstContactSolver

    solver = FirstContactSolver(kin)
    poly = random_polyhedron(3, 16, (0.03, 0.025, 0.02))
    far = poly.with_pose(pose_from_position_rpy([0.5, 0.5, 0.5], [0.0, 0.0, 0.0]))
    solver.close_hand(far)
    part = solver.scene(far).parts[0]
    assert "planes" not in part.__dict__  # no link within reach: no surface query, no planes
    near = poly.with_pose(pose_from_position_rpy([0.06, 0.01, -0.05], [0.3, -0.2, 0.1]))
    scene = solver.scene(near)
    p = scene.parts[0]
    T = near.pose
    tri = (np.asarray(poly.collision_parts[0].vertices) @ T[:3, :3].T + T[:3, 3])[np.asarray(poly.collision_parts[0].faces)]
    fresh = mesh_planes(tri, np.asarray(poly.collision_parts[0].face_normals) @ T[:3, :3].T)
    assert np.array_equal(p.planes.packed, fresh.packed)
    assert p.planes.triangles == tuple(tuple(tuple(v) for v in t) for t in tri.tolist())


def test_a_plan_computes_the_hull_widths_once(kin, monkeypatch):
    from handgrasp_ros.planning import planner, robustness

    calls = []
    real = plan_geometry.object_shape
    for mod in (planner, robustness):
        monkeypatch.setattr(mod, "object_shape", lambda o: calls.append(1) or real(o))
    plan_grasps(kin, load_object(BOX), THUMB_UP, 20, PlanOptions(top=3, robust_top=3, robust_samples=2))
    assert len(calls) == 1  # once per hold probability too before: 0.4 s each for a fine capsule


def test_hull_widths_in_blocks_equal_the_whole_product():
    tess = capsule(0.022, 0.06).collision_parts[0]  # its tessellation, as a plain mesh
    obj = from_arrays(tess.vertices, tess.faces, mass=0.15)
    shape = plan_geometry.object_shape(obj)
    hull = trimesh.convex.convex_hull(np.asarray(obj.collision_parts[0].vertices))
    normals = np.vstack([hull.face_normals, shape.axes.T])
    assert len(normals) > 256
    assert shape.min_width == float(np.ptp(shape.hull_vertices @ normals.T, axis=0).min())


@pytest.mark.parametrize(("obj", "width"), [(sphere(0.042), 0.084), (capsule(0.022, 0.06), 0.044),
                                            (cylinder(0.035, 0.05), 0.05), (cylinder(0.02, 0.1), 0.04)])
def test_an_analytic_solids_width_is_its_own(obj, width):
    shape = plan_geometry.object_shape(obj)
    assert shape.min_width == pytest.approx(width, rel=1e-12)
    tess = obj.collision_parts[0]
    inscribed = plan_geometry.object_shape(from_arrays(tess.vertices, tess.faces, mass=0.1)).min_width
    assert inscribed <= shape.min_width < inscribed + 1e-3  # the tessellation's hull lies inside the solid


# ------------------------------------------------------------------------------ large meshes
def _torus():
    m = trimesh.creation.torus(0.03, 0.012, major_sections=200, minor_sections=50)
    return from_arrays(m.vertices, m.faces, mass=0.1, name="torus")


def test_small_objects_get_no_proxy(ycb_root):
    from handgrasp_ros.objects import load_ycb

    for obj in (box([0.05, 0.09, 0.05]), sphere(0.042), capsule(0.022, 0.06), random_polyhedron(3, 16),
                load_ycb(ycb_root / "YcbPottedMeatCan")):
        assert collision_proxy(obj) is None, obj.name


def test_a_proxy_keeps_the_mass_properties_and_stays_near_the_surface():
    full = _torus()
    p = collision_proxy(full)
    assert p is not None and p.full_triangles == 20000 and 1000 <= p.triangles <= PROXY_TRIANGLES
    assert p.obj.mass == full.mass and np.array_equal(p.obj.centroid, full.centroid)
    assert p.obj.characteristic_length == full.characteristic_length and p.obj.volume == full.volume
    # each proxy vertex is the mean of a cell's vertices: within the cell's diagonal of one of them
    d, _ = cKDTree(np.asarray(full.collision_parts[0].vertices)).query(np.asarray(p.obj.collision_parts[0].vertices))
    assert d.max() <= math.sqrt(3.0) * p.cell_m
    ico = trimesh.creation.icosphere(5, 0.035)
    q = collision_proxy(from_arrays(ico.vertices, ico.faces, mass=0.1))
    assert q.obj.collision_parts[0].is_convex and q.triangles <= PROXY_TRIANGLES


def test_a_large_mesh_plans_on_the_proxy_and_reports_the_full_meshs_verdicts(kin):
    full = _torus()
    plan = plan_grasps(kin, full, THUMB_UP, 60, PlanOptions(top=4, robust_top=1, robust_samples=3))
    assert plan.proxy is not None and plan.proxy["full_triangles"] == 20000
    assert plan.to_dict()["proxy"] == plan.proxy
    assert plan.candidates and plan.object_name == "torus"
    keys = [c.key for c in plan.candidates]
    assert keys == sorted(keys, reverse=True)
    for c in plan.candidates:
        assert len(c.evaluation.object.collision_parts[0].faces) == 20000  # judged on the full mesh
        ev = evaluate_grasp(kin, full.with_pose(c.pose), THUMB_UP)  # independently, at the reported pose
        assert ev.result.holds == c.holds and ev.result.reason_code.value == c.evaluation.result.reason_code.value
        if c.holds:
            assert ev.result.tension.total_N == pytest.approx(c.tension_N, rel=1e-9, abs=1e-12)


# ------------------------------------------------------------------------------ stopping a plan
def test_a_stopped_plan_returns_the_best_so_far_and_says_why(kin):
    seen = []
    plan = plan_grasps(kin, load_object(BOX), THUMB_UP, 1000, PlanOptions(top=3),
                       progress=lambda done, total: seen.append(done),
                       stop=lambda: "cancelled" if seen and seen[-1] >= 30 else None)
    assert plan.stopped == "cancelled" and plan.evaluations == 30 and plan.robust_evaluations == 0
    assert "stopped (cancelled) after 30 of 1000 evaluations" in plan.reason
    assert plan.to_dict()["stopped"] == "cancelled"
    assert len(plan.candidates) == 3
    assert all(c.hold_probability is None for c in plan.candidates)  # none computed once stopped
    best = plan.best
    ev = evaluate_grasp(kin, load_object(BOX).with_pose(best.pose), THUMB_UP)
    assert ev.result.reason_code.value == best.evaluation.result.reason_code.value
    assert len(ev.result.contacts) == len(best.evaluation.result.contacts)


def test_a_plan_stopped_before_its_first_evaluation(kin):
    plan = plan_grasps(kin, load_object(BOX), THUMB_UP, 100, PlanOptions(), stop=lambda: "timed out after 0 s")
    assert plan.evaluations == 0 and not plan.candidates and not plan.holds
    assert plan.reason_code == "stopped" and "before the first evaluation" in plan.reason


def test_an_unstopped_plan_is_unchanged_by_a_stop_check(kin):
    a = plan_grasps(kin, load_object(BOX), THUMB_UP, 40, PlanOptions(top=3, robust_top=1, robust_samples=3))
    b = plan_grasps(kin, load_object(BOX), THUMB_UP, 40, PlanOptions(top=3, robust_top=1, robust_samples=3),
                    stop=lambda: None)
    assert b.stopped is None and [c.key for c in a.candidates] == [c.key for c in b.candidates]
    assert [c.hold_probability for c in a.candidates] == [c.hold_probability for c in b.candidates]


def test_ctrl_c_ends_a_cli_plan_with_the_best_so_far():
    proc = subprocess.Popen([sys.executable, "-m", "handgrasp_ros.cli.main", "plan", "box:size=0.05x0.09x0.05",
                             "--gravity", "0", "-1", "0", "--budget", "100000", "--top", "3", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO,
                            env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    try:
        deadline = time.monotonic() + 120
        line = ""
        while "evaluations" not in line:  # the first progress line: the plan is running
            assert time.monotonic() < deadline and proc.poll() is None
            line = proc.stderr.readline()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    d = json.loads(out)
    assert d["stopped"] == "interrupted" and 0 < d["evaluations"] < 100000 and len(d["candidates"]) == 3
    assert "stopped (interrupted)" in d["reason"]
    assert f"interrupted after {d['evaluations']} of 100000 evaluations" in err and "Traceback" not in err
