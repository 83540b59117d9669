"""Spheres, capsules and cylinders keep their analytic geometry in first contact, nearest
points and normals (boxes are exact as their 8-vertex polyhedron); checked on held-out random
poses against closed forms written here (tests/geometry_helpers.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_helpers import (
    capsule_axis,
    point_segment_nearest,
    segment_box_distance,
    segment_cylinder_distance,
    segment_segment_nearest,
)

from handgrasp_ros.contacts import CONTACT, GAP_TOL, FirstContactSolver, kernel, surface
from handgrasp_ros.contacts.contact_query import ContactScene
from handgrasp_ros.contacts.hand_geometry import HandGeometry
from handgrasp_ros.objects import box, capsule, cylinder, pose_from_position_rpy, sphere

_geometry = kernel._geometry


def true_distance(obj, e0, e1, r) -> float:
    """Closed-form distance (m) from a capsule (axis e0-e1, radius r) to a primitive object."""
    T = obj.pose
    c, a = T[:3, 3], T[:3, 2]
    if obj.kind == "sphere":
        x = point_segment_nearest(c, e0, e1)
        return float(np.linalg.norm(x - c)) - obj.params["radius"] - r
    if obj.kind == "capsule":
        h = 0.5 * obj.params["length"]
        x, y = segment_segment_nearest(e0, e1, c - h * a, c + h * a)
        return float(np.linalg.norm(x - y)) - obj.params["radius"] - r
    if obj.kind == "cylinder":
        return segment_cylinder_distance(e0, e1, T, obj.params["radius"], obj.params["length"]) - r
    return segment_box_distance(e0, e1, T, obj.params["size"]) - r


def _random_object(rng, kind):
    pose = pose_from_position_rpy(rng.uniform([0.05, -0.03, -0.09], [0.11, 0.03, -0.04]), rng.uniform(-math.pi, math.pi, 3))
    if kind == "sphere":
        return sphere(float(rng.uniform(0.015, 0.035)), pose=pose)
    if kind == "capsule":
        return capsule(float(rng.uniform(0.01, 0.025)), float(rng.uniform(0.02, 0.06)), pose=pose)
    if kind == "cylinder":
        return cylinder(float(rng.uniform(0.012, 0.03)), float(rng.uniform(0.02, 0.08)), pose=pose)
    return box(rng.uniform(0.02, 0.07, 3).tolist(), pose=pose)


def _angle(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))


KINDS = ("sphere", "capsule", "cylinder", "box")


@pytest.mark.parametrize("kind", KINDS)
def test_kernel_distance_is_the_closed_form(hand, kind):
    """The compiled capsule distance against segment-sphere, segment-segment, segment-cylinder
    and segment-box closed forms, ~300 random separated capsules per kind (a lower bound, exact
    to 1e-9 m; a sphere's and a capsule's to round-off)."""
    rng = np.random.default_rng({"sphere": 71, "capsule": 72, "cylinder": 73, "box": 74}[kind])

    worst = 0.0
    n = 0
    for _ in range(20):
        obj = _random_object(rng, kind)
        ko = ContactScene(hand, obj).kernel_object
        c = obj.pose[:3, 3]
        for _ in range(15):
            d = rng.normal(size=3)
            p = c + d / np.linalg.norm(d) * rng.uniform(0.02, 0.09)
            ax = rng.normal(size=3)
            ax *= rng.uniform(0.005, 0.03) / np.linalg.norm(ax)
            e0, e1, r = p - ax, p + ax, 0.008
            ref = true_distance(obj, e0, e1, r)
            if ref <= 1e-6:
                continue
            got, _n = _geometry.capsule_distance(ko, tuple(e0), tuple(e1), r)
            assert got <= ref + 1e-12
            worst = max(worst, ref - got)
            n += 1
    assert n >= 150
    assert worst < (1e-12 if kind in ("sphere", "capsule") else 1e-9), worst


@pytest.fixture(scope="module")
def hand(kin):
    return HandGeometry.from_kinematics(kin)


def _search(solver, obj, compiled):
    saved = surface._geometry
    solver.compiled = compiled
    if not compiled:
        surface._geometry = None
    try:
        return solver.close_hand(obj)
    finally:
        solver.compiled = True
        surface._geometry = saved


def _check_stop(solver, obj, hc):
    """Every accepted finger stops with its touching link within the stopping window of the
    analytic solid (0 <= d <= gap_tol), no link of the finger overlapping it, and each contact
    on the solid's surface with its analytic inward normal."""
    touched = 0
    for name, r in hc.results.items():
        if r.status != CONTACT:
            continue
        touched += 1
        f = solver.fingers[name]
        angles = {j.name: float(a) for j, a in zip(f.joints, r.angles)}
        dists = {l: true_distance(obj, *capsule_axis(solver.hand, l, angles)) for l in f.links}
        assert -1e-12 <= dists[r.first_link] <= GAP_TOL + 1e-12, (name, dists)
        assert min(dists.values()) >= -1e-12
        for c in r.contacts:
            _check_surface_point(obj, c)
    return touched


def _check_surface_point(obj, c):
    T = obj.pose
    ctr, a = T[:3, 3], T[:3, 2]
    x = c.point
    if obj.kind in ("sphere", "capsule"):
        h = 0.0 if obj.kind == "sphere" else 0.5 * obj.params["length"]
        q = point_segment_nearest(x, ctr - h * a, ctr + h * a)
        assert abs(np.linalg.norm(x - q) - obj.params["radius"]) < 1e-9
        assert _angle(c.normal, q - x) < 1e-9
        assert c.feature == "face" and c.face == -1
    elif obj.kind == "cylinder":
        z = float((x - ctr) @ a)
        rho = float(np.linalg.norm(x - ctr - z * a))
        R, h = obj.params["radius"], 0.5 * obj.params["length"]
        on_side, on_cap = abs(rho - R) < 1e-9 and abs(z) <= h + 1e-9, abs(abs(z) - h) < 1e-9 and rho <= R + 1e-9
        assert on_side or on_cap
        if c.feature == "face" and on_cap and not on_side:
            assert np.allclose(c.normal, -math.copysign(1.0, z) * a, atol=1e-9)
        elif c.feature == "face":
            u = (x - ctr - z * a) / rho
            assert np.allclose(c.normal, -u, atol=1e-9)
        else:  # the rim: the normal lies between the cap's and the side's
            assert c.feature == "edge"
            u = (x - ctr - z * a) / rho
            assert float(c.normal @ -u) >= -1e-9 and float(c.normal @ (-math.copysign(1.0, z) * a)) >= -1e-9
    else:
        assert c.feature in ("face", "edge", "vertex") and c.face >= 0


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
@pytest.mark.parametrize("kind", KINDS)
def test_first_contact_on_the_analytic_surface(kin, kind, compiled):
    """Held-out random poses: each finger stops within gap_tol of the closed-form solid (not of
    its tessellation), with its contacts on the analytic surface."""
    solver = FirstContactSolver(kin)
    rng = np.random.default_rng({"sphere": 81, "capsule": 82, "cylinder": 83, "box": 84}[kind])
    touched = 0
    tried = 0
    while touched < 12 and tried < 60:
        tried += 1
        obj = _random_object(rng, kind)
        hc = _search(solver, obj, compiled)
        if any(r.status == "in_collision_at_open" for r in hc.results.values()):
            continue
        touched += _check_stop(solver, obj, hc)
    assert touched >= 12


def test_issue_sphere_example_stops_on_the_sphere(kin):
    """The grazing sphere of issue 13 (the icosphere stopped 3.4e-3 in s off): the compiled and
    the Python search stop every touching finger within gap_tol of the true sphere, at the
    same fold."""
    obj = sphere(0.0322, pose=pose_from_position_rpy((0.1295, 0.0379, -0.0769), (0.717, 2.820, -1.926)))
    solver = FirstContactSolver(kin)
    a = _search(solver, obj, True)
    b = _search(solver, obj, False)
    assert _check_stop(solver, obj, a) >= 1
    _check_stop(solver, obj, b)
    for name in a.results:
        sa, sb = a.results[name].s_contact, b.results[name].s_contact
        assert (sa is None) == (sb is None)
        if sa is not None:
            assert abs(sa - sb) < 1e-4


def test_scene_uses_the_solid_not_the_mesh(hand):
    """A capsule placed 2e-5 m off the analytic sphere reads 2e-5 in coal's and the kernel's
    distance; the icosphere's faces (up to 4.5e-5 m inside) would read more."""
    obj = sphere(0.03)
    scene = ContactScene(hand, obj)
    assert scene.analytic == ("sphere", 0.03, 0.0) and scene.parts[0].prim is not None
    e0, e1 = np.array([0.0, -0.01, 0.03 + 0.008 + 2e-5]), np.array([0.0, 0.01, 0.03 + 0.008 + 2e-5])
    got, _ = _geometry.capsule_distance(scene.kernel_object, tuple(e0), tuple(e1), 0.008)
    assert abs(got - 2e-5) < 1e-15
    mesh_gap = 0.03 - np.linalg.norm(obj.collision_parts[0].triangles.mean(axis=1), axis=1).min()
    assert mesh_gap > 1e-5  # the tessellation is far outside the window


def test_primitive_mass_properties_are_closed_forms():
    r, l, rho = 0.03, 0.05, 1000.0
    assert sphere(r).volume == pytest.approx(4 / 3 * math.pi * r**3, rel=1e-14)
    assert sphere(r).mass == pytest.approx(rho * 4 / 3 * math.pi * r**3, rel=1e-14)
    assert cylinder(r, l).volume == pytest.approx(math.pi * r * r * l, rel=1e-14)
    assert capsule(r, l).mass == pytest.approx(rho * (math.pi * r * r * l + 4 / 3 * math.pi * r**3), rel=1e-14)
    assert box([0.01, 0.02, 0.03]).volume == pytest.approx(6e-6, rel=1e-14)
    for o in (sphere(r), cylinder(r, l), capsule(r, l), box([0.01, 0.02, 0.03])):
        assert np.array_equal(o.centroid, np.zeros(3))
    assert sphere(r).characteristic_length == r
    assert cylinder(r, l).characteristic_length == pytest.approx(math.hypot(r, l / 2), rel=1e-15)
    assert capsule(r, l).characteristic_length == pytest.approx(l / 2 + r, rel=1e-15)


def _rim_reference(e0, e1, cc, a, R):
    """The exact nearest points of a segment and a circle (centre cc, unit normal a, radius R):
    the point-to-circle distance ``hypot(rho - R, z)`` minimised along the segment (dense
    sampling, then a bounded scalar minimisation), its circle point radially."""
    from scipy.optimize import minimize_scalar

    def dist(t):
        p = e0 + t * (e1 - e0)
        z = float((p - cc) @ a)
        return math.hypot(float(np.linalg.norm(p - cc - z * a)) - R, z)

    ts = np.linspace(0.0, 1.0, 4001)
    k = int(np.argmin([dist(t) for t in ts]))
    t = minimize_scalar(dist, bounds=(ts[max(k - 1, 0)], ts[min(k + 1, 4000)]), method="bounded",
                        options={"xatol": 1e-14}).x
    p = e0 + t * (e1 - e0)
    radial = p - cc - float((p - cc) @ a) * a
    return p, cc + R * radial / np.linalg.norm(radial)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_cylinder_rim_normals_are_the_capsule_normal(kin, compiled):
    """At a cylinder's rim (an edge) the normal is the capsule's, within 1e-6 rad of the exact
    segment-circle nearest points (GJK's witness on the curved rim alone is ~1e-2 rad off)."""
    solver = FirstContactSolver(kin)
    rng = np.random.default_rng(91)
    rims, worst = 0, 0.0
    for _ in range(40):
        obj = _random_object(rng, "cylinder")
        c, a = obj.pose[:3, 3], obj.pose[:3, 2]
        L, R = obj.params["length"], obj.params["radius"]
        for name, r in _search(solver, obj, compiled).results.items():
            if r.status != CONTACT:
                continue
            f = solver.fingers[name]
            angles = {j.name: float(x) for j, x in zip(f.joints, r.angles)}
            for ct in r.contacts:
                if ct.feature != "edge":
                    continue
                e0, e1, _rad = capsule_axis(solver.hand, ct.link, angles)
                cc = c + math.copysign(0.5 * L, float((ct.point - c) @ a)) * a
                p, q = _rim_reference(e0, e1, cc, a, R)
                worst = max(worst, _angle(ct.normal, q - p))
                assert np.linalg.norm(ct.point - q) < 1e-8
                rims += 1
    assert rims >= 10
    assert worst < 1e-6, worst
