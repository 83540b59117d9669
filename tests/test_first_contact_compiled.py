"""The compiled first-contact search (contacts/_geometry.c) against coal, exact references and
the Python search it replaces."""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest
from geometry_helpers import l_shape

from handgrasp_ros.contacts import FirstContactSolver, kernel
from handgrasp_ros.contacts.contact_query import LEAF_SIZE, coal_bvh, coal_convex
from handgrasp_ros.contacts.surface import closest_points_on_triangles
from handgrasp_ros.objects import from_arrays, load_ycb, pose_from_position_rpy, random_polyhedron
from handgrasp_ros.objects.polyhedron import random_hull

_geometry = kernel._geometry


def _at(p, rpy=(0.0, 0.0, 0.0)):
    return pose_from_position_rpy(p, rpy)


def test_the_compiled_search_is_built_and_used(kin):
    """setup.py builds the kernel (a C compiler is part of the set-up): the suite must not
    silently fall back to the Python search."""
    assert _geometry is not None, "handgrasp_ros.contacts._geometry was not built (pip install -e . builds it)"
    solver = FirstContactSolver(kin)
    assert solver.compiled and all(f.packed is not None for f in solver.fingers.values())
    obj = random_polyhedron(3, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045))
    assert solver.scene(obj).kernel_object is not None


def _capsule_tf(p, axis):
    """coal pose of a capsule (its axis along local z) centred at p along the unit axis."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, axis)
    s, c = float(np.linalg.norm(v)), float(z @ axis)
    if s < 1e-12:
        R = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        R = np.eye(3) + K + K @ K * ((1 - c) / s**2)
    return coal.Transform3s(R, np.asarray(p, dtype=float))


def _random_capsules(rng, centre, reach, n):
    for _ in range(n):
        d = rng.normal(size=3)
        p = centre + d / np.linalg.norm(d) * rng.uniform(0.0, reach)
        ax = rng.normal(size=3)
        ax /= np.linalg.norm(ax)
        yield p, ax, rng.uniform(0.0, 0.04), rng.uniform(0.002, 0.008)


def test_gjk_lower_bound_is_exact_on_convex_polyhedra():
    """Against coal's GJK (which stops up to ~5e-7 m above the distance) and, on a subset and
    wherever the two differ, an independent exact reference (the hull's triangles: separated,
    the nearest pair lies on them)."""
    rng = np.random.default_rng(1)
    n_sep = n_over = n_ref = 0
    for seed in range(12):
        m = random_hull(seed, 16, (0.03, 0.02, 0.02))
        obj = from_arrays(m.vertices, m.faces, mass=0.1)
        ko = kernel_object_of(obj)
        cv = coal_convex(m)
        tri = np.asarray(m.triangles)
        for i, (p, ax, L, r) in enumerate(_random_capsules(rng, m.vertices.mean(axis=0), 0.07, 150)):
            e0, e1 = p - 0.5 * L * ax, p + 0.5 * L * ax
            dc = coal.distance(coal.Capsule(r, L), _capsule_tf(p, ax), cv, coal.Transform3s(),
                               coal.DistanceRequest(), coal.DistanceResult())
            d, n = _geometry.capsule_distance(ko, tuple(e0), tuple(e1), r)
            if dc > 0.0:
                n_sep += 1
                assert abs(d - dc) <= 1e-6
                assert abs(np.linalg.norm(n) - 1.0) < 1e-12
                if i % 25 == 0 or abs(d - dc) > 1e-9:
                    n_ref += 1
                    ref = _reference_distance(e0, e1, tri) - r
                    assert ref - 1e-10 <= d <= ref + 1e-12  # a lower bound, and a tight one
            else:
                n_over += 1
                assert d <= 1e-12
    assert n_sep > 500 and n_over > 100 and n_ref > 30


def kernel_object_of(obj):
    from handgrasp_ros.contacts.contact_query import ContactScene
    from handgrasp_ros.contacts.hand_geometry import HandGeometry
    from handgrasp_ros.hand.chain import HandTree

    scene = ContactScene(HandGeometry(HandTree("palm", {}, {}), {}), obj)
    return scene.kernel_object


def _reference_distance(e0, e1, tri, n=4001):
    """Segment to triangles, independently: the segment sampled densely, each sample's nearest
    triangle point (numpy), then a golden-section polish on the best triangle."""
    t = np.linspace(0.0, 1.0, n)
    pts = e0 + t[:, None] * (e1 - e0)
    best, arg = math.inf, None
    for k in range(len(tri)):
        q = closest_points_on_triangles(pts, np.repeat(tri[k][None], n, axis=0))
        d = np.linalg.norm(q - pts, axis=1)
        i = int(np.argmin(d))
        if d[i] < best:
            best, arg = float(d[i]), (k, i)
    k, i = arg
    lo, hi = t[max(0, i - 1)], t[min(n - 1, i + 1)]
    def f(u):
        return float(np.linalg.norm(closest_points_on_triangles((e0 + u * (e1 - e0))[None], tri[k][None])[0]
                                    - (e0 + u * (e1 - e0))))
    g = (math.sqrt(5) - 1) / 2
    for _ in range(80):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if f(a) < f(b):
            hi = b
        else:
            lo = a
    return min(best, f(0.5 * (lo + hi)))


def test_mesh_distance_is_exact_on_a_non_convex_part():
    obj = l_shape(np.eye(4))
    ko = kernel_object_of(obj)
    assert len(ko[5]) >= 2  # the L's 24 triangles in leaves of at most LEAF_SIZE
    assert max(np.diff(ko[6])) <= LEAF_SIZE
    _assert_leaves_hold_their_triangles(ko)
    tri = obj.parts_in_palm()[0].triangles
    bvh = coal_bvh(obj.collision_parts[0])
    rng = np.random.default_rng(3)
    n_sep = 0
    for p, ax, L, r in _random_capsules(rng, np.zeros(3), 0.06, 60):
        e0, e1 = p - 0.5 * L * ax, p + 0.5 * L * ax
        d, _n = _geometry.capsule_distance(ko, tuple(e0), tuple(e1), r)
        ref = _reference_distance(e0, e1, tri) - r
        assert d == pytest.approx(ref, abs=1e-9)
        dc = coal.distance(coal.Capsule(r, L), _capsule_tf(p, ax), bvh, coal.Transform3s(),
                           coal.DistanceRequest(), coal.DistanceResult())
        if dc > 0.0:
            n_sep += 1
            assert abs(d - dc) < 1e-6  # coal's BVH: its leaves' GJK tolerance
    assert n_sep > 20


def _assert_leaves_hold_their_triangles(ko):
    tris, leaf_s, start = ko[3].reshape(-1, 3, 3), ko[5], ko[6]
    for l in range(len(leaf_s)):
        pts = tris[start[l]:start[l + 1]].reshape(-1, 3)
        assert np.linalg.norm(pts - leaf_s[l, :3], axis=1).max() <= leaf_s[l, 3] * (1 + 1e-12)


def test_mesh_distance_over_several_non_convex_parts_and_poses():
    """Two L-shaped parts of one body and a convex one, in two poses (the leaves are computed
    once, in the parts' frame): the distance is the exact minimum over both parts' triangles."""
    import trimesh as tm

    from handgrasp_ros.contacts.contact_query import ContactScene
    from handgrasp_ros.contacts.hand_geometry import HandGeometry
    from handgrasp_ros.hand.chain import HandTree
    from handgrasp_ros.objects.body import GraspObject

    a = l_shape(np.eye(4)).collision_parts[0]
    b = a.copy()
    b.apply_translation([0.0, 0.07, 0.0])
    c = tm.creation.box(extents=[0.01, 0.01, 0.01])
    c.apply_translation([0.05, 0.0, 0.0])
    obj = GraspObject.from_parts("two Ls", [a, b, c], mass=0.2)
    scene = ContactScene(HandGeometry(HandTree("palm", {}, {}), {}), obj)
    rng = np.random.default_rng(4)
    for pose in (np.eye(4), _at([0.02, -0.01, 0.03], (0.3, -0.5, 1.1))):
        scene.set_object_pose(pose)
        ko = scene.kernel_object
        assert list(ko[7]) == [0, len(ko[5]) // 2, len(ko[5]), len(ko[5])]  # the box has no leaves
        _assert_leaves_hold_their_triangles(ko)
        tri = np.vstack([p.triangles for p in scene.parts])
        for p, ax, L, r in _random_capsules(rng, pose[:3, 3] + [0.0, 0.035, 0.0], 0.07, 25):
            e0, e1 = p - 0.5 * L * ax, p + 0.5 * L * ax
            d, _n = _geometry.capsule_distance(ko, tuple(e0), tuple(e1), r)
            ref = _reference_distance(e0, e1, tri) - r
            if ref > 0.0:
                assert d == pytest.approx(ref, abs=1e-9)
            else:  # overlapping a convex part, or inside an L (its surface distance, as a BVH)
                assert d <= ref + 1e-9 or d == pytest.approx(ref, abs=1e-9)


def _compare(kin, objects, ds_tol):
    """Compiled and Python searches: same statuses and links, folds within ds_tol; the compiled
    one certified (clear just before, touching at its fold)."""
    compiled = FirstContactSolver(kin)
    python = FirstContactSolver(kin)
    python.compiled = False
    touched = 0
    for obj in objects:
        a, b = compiled.close_hand(obj), python.close_hand(obj)
        scene = python.scene(obj)
        for f in a.results:
            ra, rb = a.results[f], b.results[f]
            assert ra.status == rb.status and ra.first_link == rb.first_link, (f, ra.message, rb.message)
            if ra.s_contact is None:
                continue
            touched += 1
            assert abs(ra.s_contact - rb.s_contact) <= ds_tol
            fi = python.fingers[f]
            python.sweep(fi).place_finger(scene, max(0.0, ra.s_contact - 1e-4))
            assert all(scene.link_distance(link) > 0.0 for link in fi.links)
            python.sweep(fi).place_finger(scene, ra.s_contact)
            assert 0.0 <= scene.link_distance(ra.first_link) <= 1e-5 + 1e-7
            # the contacts at the stop: the same links, points and normals
            def key(c):
                return (c.link, c.part)
            ca, cb = sorted(ra.contacts, key=key), sorted(rb.contacts, key=key)
            assert [key(c) for c in ca] == [key(c) for c in cb]
            for x, y in zip(ca, cb):
                np.testing.assert_allclose(x.point, y.point, atol=2e-4)
                assert x.depth == 0.0 and x.finger == y.finger == f
                if ds_tol < 1e-6:  # the same fold: the same nearest points, faces and normals
                    np.testing.assert_allclose(x.point, y.point, atol=1e-6)
                    assert x.feature == y.feature and x.face == y.face
                    np.testing.assert_allclose(x.normal, y.normal, atol=1e-9)
    return touched


def test_compiled_search_agrees_with_python_on_polyhedra(kin):
    objs = [random_polyhedron(seed, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045)) for seed in range(40)]
    assert _compare(kin, objs, 1e-9) > 40


@pytest.mark.parametrize("x,z", [(0.10, -0.05), (0.09, -0.045), (0.11, -0.06)])
def test_compiled_search_agrees_with_python_on_a_non_convex_part(kin, x, z):
    # Python bounds the part by its hull's distance and coal's BVH; the kernel measures the
    # triangles exactly: different steps, the same first contacts within the certificate band
    assert _compare(kin, [l_shape(_at([x, 0.0, z]))], 2e-3) >= 2


@pytest.mark.parametrize("name,position", [("YcbBanana", [0.09, 0.0, -0.06]), ("YcbPear", [0.08, 0.0, -0.10]),
                                           ("YcbHammer", [0.09, 0.0, -0.06])])
def test_compiled_search_agrees_with_python_on_ycb(kin, ycb_root, name, position):
    obj = load_ycb(ycb_root / name, pose=_at(position), with_visual=False)
    assert _compare(kin, [obj], 2e-3) >= 1


def test_bad_object_arrays_raise_value_errors(kin):
    solver = FirstContactSolver(kin)
    obj = random_polyhedron(3, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045))
    ko = solver.scene(obj).kernel_object
    f = solver.fingers["index"].packed
    args = (1.0, 1e-5, 1, math.inf, 1, 1e-4)
    assert _geometry.search(f, ko, *args)[0] == 0
    with pytest.raises(ValueError, match="offsets"):
        _geometry.search(f, (ko[0], np.array([0, 3], dtype=np.int32), *ko[2:]), *args)
    with pytest.raises(ValueError, match="wrong length"):
        _geometry.search(f[:-1], ko, *args)
    with pytest.raises(ValueError, match="multiple"):
        _geometry.search(f, (ko[0].ravel()[:-1].copy(), *ko[1:]), *args)
    with pytest.raises(TypeError, match="tuple of 9"):
        _geometry.search(f, ko[:7], *args)
