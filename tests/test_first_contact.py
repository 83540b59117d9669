"""First contacts: closed-form cases, thin plates, random polyhedra, Hwang 2025's grid, the cup."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from geometry_helpers import inside_convex, l_shape, normal_in_cone
from scipy.optimize import brentq

from bench.study_grid_contact import chain_points, grid_first_contact
from handgrasp_ros.contacts import (
    CONTACT,
    IN_COLLISION_AT_OPEN,
    NO_CONTACT,
    PROXIMAL_FIRST,
    FirstContactSolver,
    close_hand,
)
from handgrasp_ros.exceptions import ContactError
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.objects import box, load_object, pose_from_position_rpy, random_polyhedron, sphere
from handgrasp_ros.resources import node_parameters


def _at(p, rpy=(0.0, 0.0, 0.0)):
    return pose_from_position_rpy(p, rpy)


@pytest.fixture(scope="module")
def solver(kin):
    return FirstContactSolver(kin)


def _first_root(g, s_hi=1.0, n=4000):
    s = np.linspace(0.0, s_hi, n + 1)
    v = np.array([g(x) for x in s])
    k = int(np.flatnonzero(v <= 0)[0])
    return brentq(g, s[k - 1], s[k], xtol=1e-13)


def _seg_point_distance(a, b, c):
    t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(a + t * (b - a) - c))


def test_plane_below_the_finger_closed_form(kin, solver, hand_config):
    h = 0.045  # top face of a large slab at z = -h
    obj = box([0.3, 0.3, 0.02], pose=_at([0.1, 0.0, -h - 0.01]))
    fc = hand_config.finger("index")

    def lowest_gap(s):  # lowest point of the capsule chain above the plane
        pts = chain_points(fc, (fc.joint_per_fold * s)[None])[0]
        return min(min(pts[j, 2], pts[j + 1, 2]) - fc.link_radii[j] for j in range(fc.n_joints)) + h

    s_exact = _first_root(lowest_gap)
    r = solver.first_contact(obj, "index")
    assert r.status == CONTACT
    assert abs(r.s_contact - s_exact) * fc.fold_to_mcp < 1e-4
    assert r.s_contact <= s_exact + 1e-12  # conservative: never past the contact
    # the thumb hangs through the slab at s = 0: its own error, the others still work
    hc = solver.close_hand(obj)
    assert hc.results["thumb"].status == IN_COLLISION_AT_OPEN and hc.results["thumb"].s_contact is None
    assert hc.results["middle"].status == CONTACT
    assert hc.folds(1.0)["thumb"] == 0.0


def test_sphere_in_front_of_the_finger_closed_form(kin, solver, hand_config):
    fc = hand_config.finger("middle")
    c = np.array([0.11, fc.base_xyz[1], -0.045])
    R = 0.015
    obj = sphere(R, pose=_at(c))
    # tessellation: facets lie at most this far inside the sphere
    mesh = obj.collision_parts[0]
    R_in = float(np.min(np.abs(np.einsum("ij,ij->i", mesh.face_normals, mesh.triangles[:, 0]))))

    def gap(s, radius):
        pts = chain_points(fc, (fc.joint_per_fold * s)[None])[0]
        return min(_seg_point_distance(pts[j], pts[j + 1], c) - fc.link_radii[j] for j in range(fc.n_joints)) - radius

    s_out, s_in = _first_root(lambda s: gap(s, R)), _first_root(lambda s: gap(s, R_in))
    r = solver.first_contact(obj, "middle")
    assert r.status == CONTACT and r.first_link == "middle_distal"
    assert s_out - 1e-4 / fc.fold_to_mcp <= r.s_contact <= s_in + 1e-4 / fc.fold_to_mcp
    assert abs(r.s_contact - s_out) * fc.fold_to_mcp < 1e-4
    (ct,) = [x for x in r.contacts if x.link == "middle_distal"]
    np.testing.assert_allclose(ct.normal, (c - ct.point) / np.linalg.norm(c - ct.point), atol=2e-2)


def test_thin_plate_is_not_skipped(kin, solver):
    # a 1 mm wall across the index fingertip's path
    plate = box([0.001, 0.03, 0.05], pose=_at([0.125, 0.0285, -0.045]))
    r = solver.first_contact(plate, "index")
    assert r.status == CONTACT
    scene = solver.scene(plate)
    _assert_touch_not_penetrate(solver, scene, r)


def _assert_touch_not_penetrate(solver, scene, r, back=1e-4):
    f = solver.fingers[r.finger]
    solver.sweep(f).place_finger(scene, max(0.0, r.s_contact - back))
    for link in f.links:
        assert scene.link_distance(link) > 0.0, f"{link} penetrates before s_contact"
    solver.sweep(f).place_finger(scene, r.s_contact)
    assert 0.0 <= scene.link_distance(r.first_link) <= 1e-5


def test_random_polyhedra_touch_without_penetration(solver):
    n_touch = 0
    for seed in range(40):
        obj = random_polyhedron(seed, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045))
        hc = solver.close_hand(obj)
        scene = solver.scene(obj)
        part = obj.parts_in_palm()[0]
        for r in hc.results.values():
            if r.status != CONTACT:
                continue
            n_touch += 1
            _assert_touch_not_penetrate(solver, scene, r)
            assert any(c.link == r.first_link for c in r.contacts)
            for c in r.contacts:
                assert normal_in_cone(part, c.point, c.normal)
                assert c.feature != "face" or inside_convex(part, c.point + 1e-4 * c.normal)
    assert n_touch > 40


def test_tip_first_mode_reports_proximal_first(solver):
    # a low slab under the middle links of the index: the middle link hits first
    obj = box([0.03, 0.03, 0.01], pose=_at([0.085, 0.0285, -0.03]))
    any_link = solver.first_contact(obj, "index", mode="any_link")
    tip = solver.first_contact(obj, "index", mode="tip_first")
    assert any_link.status == CONTACT and any_link.first_link != "index_distal"
    assert tip.status == PROXIMAL_FIRST and tip.first_link == any_link.first_link
    assert tip.s_contact == pytest.approx(any_link.s_contact)
    hc = solver.close_hand(obj, mode="tip_first")
    assert all(c.finger != "index" for c in hc.contacts)
    assert any(c.finger == "index" for c in hc.all_contacts)


def test_no_contact_and_bad_arguments(solver):
    far = sphere(0.01, pose=_at([0.5, 0.5, 0.5]))
    r = solver.first_contact(far, "ring")
    assert r.status == NO_CONTACT and r.s_contact is None
    with pytest.raises(ContactError):
        solver.first_contact(far, "ring", mode="sideways")
    with pytest.raises(ContactError):
        solver.first_contact(far, "wrist")


def test_agrees_with_the_hwang_2025_grid(hand_config):
    """Thin links (Hwang 2025's fingertip is a line): our first contact vs the grid (step 0.02)."""
    thin = dataclasses.replace(hand_config, fingers=tuple(
        dataclasses.replace(f, link_radii=tuple(1e-6 for _ in f.link_radii)) for f in hand_config.fingers))
    kin = HandKinematics(thin)
    solver = FirstContactSolver(kin)
    step = 0.02
    compared = agree = 0
    for seed in range(40):
        obj = random_polyhedron(seed, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045))
        for f in thin.finger_names:
            r = solver.first_contact(obj, f, mode="tip_first")
            if r.status != CONTACT:
                continue
            g = grid_first_contact(kin, obj, f, step)
            ds = step / thin.finger(f).fold_to_mcp
            compared += 1
            if g is None:  # the tip passed through, or the DIP entered, between grid points
                continue
            assert g >= r.s_contact - 1e-6  # the grid cannot see a contact earlier
            agree += g <= r.s_contact + ds + 1e-9
    assert compared >= 30
    assert agree >= 0.9 * compared


def _cup(repo):
    params = node_parameters("contact_node", repo / "config" / "handgrasp.yaml")
    keys = ("shape", "radius", "length", "mass", "density", "position", "orientation_rpy")
    return load_object({k: params[k] for k in keys if k in params})


def test_default_cup_thumb_opposes_fingers(kin, repo):
    cup = _cup(repo)
    hc = close_hand(kin, cup)
    assert not hc.palm_contacts
    touched = {f: r for f, r in hc.results.items() if r.status == CONTACT}
    assert "thumb" in touched and len(touched) >= 3
    assert all(r.s_contact > 0.01 for r in touched.values())
    n_thumb = np.mean([c.normal for c in touched["thumb"].contacts], axis=0)
    others = [c for f, r in touched.items() if f != "thumb" for c in r.contacts]
    assert any(float(n_thumb @ c.normal) < 0 for c in others)
    # commanded folds beyond contact stop at it
    folds = hc.folds(0.8)
    for f, r in touched.items():
        assert folds[f] == pytest.approx(r.s_contact)
    angles = hc.joint_angles(0.8)
    assert angles.shape == (kin.n_joints,)


# ------------------------------------------------------------------ fast paths
def test_broad_phase_skips_fingers_that_cannot_reach(kin, solver):
    far = sphere(0.01, pose=_at([0.5, 0.5, 0.5]))
    hc = solver.close_hand(far)
    assert all(r.status == NO_CONTACT and r.evaluations == 0 for r in hc.results.values())
    # a small ball near the index tip: the answers are unchanged
    ball = sphere(0.006, pose=_at([0.115, 0.0285, -0.03]))
    plain = FirstContactSolver(kin, broad_phase=False)
    a, b = solver.close_hand(ball), plain.close_hand(ball)
    assert a.results["index"].status == CONTACT
    assert sum(r.evaluations for r in a.results.values()) <= sum(r.evaluations for r in b.results.values())
    for f in a.results:
        assert a.results[f].status == b.results[f].status
        assert a.results[f].s_contact == b.results[f].s_contact
        assert a.results[f].evaluations <= b.results[f].evaluations


def test_capsule_end_acceleration_bound_holds(solver):
    from handgrasp_ros.spatial import quat_rotate

    h = 1e-4
    for f in solver.fingers.values():
        for j, cap in enumerate(f.general.capsules):
            assert cap is not None
            _r, ends, accel = cap
            for s in np.linspace(h, 1.2, 121):
                for e_local, A in zip(ends, accel):
                    def e(x, f=f, j=j, e_local=e_local):
                        p, q = f.general.poses(x, j)[j]
                        return np.asarray(p) + np.asarray(quat_rotate(q, e_local))
                    acc = (e(s + h) - 2.0 * e(s) + e(s - h)) / h**2
                    assert np.linalg.norm(acc) <= A * (1.0 + 1e-4) + 1e-6


def test_second_order_steps_agree_with_plain_advancement(kin, solver):
    plain = FirstContactSolver(kin, newton=False)
    ev_fast = ev_plain = 0
    for seed in range(25):
        obj = random_polyhedron(seed, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045))
        a, b = solver.close_hand(obj), plain.close_hand(obj)
        for f in a.results:
            ra, rb = a.results[f], b.results[f]
            ev_fast += ra.evaluations
            ev_plain += rb.evaluations
            assert ra.status == rb.status and ra.first_link == rb.first_link
            if ra.s_contact is not None:
                # both stop in the band d in (gap_tol / 2, gap_tol] (wider in fold where a link grazes)
                assert abs(ra.s_contact - rb.s_contact) < 1e-3
                _assert_touch_not_penetrate(solver, solver.scene(obj), ra)
                _assert_clear_before(solver, solver.scene(obj), ra, solver.gap_tol / 2)
    assert ev_fast < 0.6 * ev_plain


def _assert_clear_before(solver, scene, r, level, n=150):
    """Dense check of the certificate: every link is farther than ``level`` on [0, s_contact)."""
    f = solver.fingers[r.finger]
    for s in np.linspace(0.0, r.s_contact, n, endpoint=False):
        solver.sweep(f).place_finger(scene, s)
        for link in f.links:
            assert scene.link_distance(link) > level


def test_thin_plate_and_corner_with_the_fcl_only_path(kin):
    fcl_only = FirstContactSolver(kin, use_coal=False)
    plate = box([0.001, 0.03, 0.05], pose=_at([0.125, 0.0285, -0.045]))
    r = fcl_only.first_contact(plate, "index")
    assert r.status == CONTACT
    _assert_touch_not_penetrate(fcl_only, fcl_only.scene(plate), r)
    # a corner (a box turned 45 deg about two axes) right under the middle fingertip's path
    corner = box([0.02, 0.02, 0.02], pose=_at([0.11, 0.0095, -0.05], (math.pi / 4, math.pi / 4, 0.0)))
    for sv in (fcl_only, FirstContactSolver(kin)):
        r = sv.first_contact(corner, "middle")
        assert r.status == CONTACT
        _assert_touch_not_penetrate(sv, sv.scene(corner), r)


def test_planar_kinematics_agree_with_the_quaternion_chain(solver):
    """The plain-float frames of a planar finger (placement, origins, bounding centre) vs the chain."""
    scene = solver.scene(sphere(0.01, pose=_at([0.1, 0.0, -0.05])))
    for f in solver.fingers.values():
        assert f.planar is not None and not f.not_planar
        for s in np.linspace(0.0, 1.2, 13):
            chain = f.general.poses(s, len(f.links) - 1)
            os = f.planar.chain.origins(s, len(f.links) - 1)
            for j, link in enumerate(f.links):
                np.testing.assert_allclose(os[j], chain[j][0], atol=1e-15)
                os2, _trig = f.planar.place(scene, s, j)
                np.testing.assert_allclose(os2, os[: j + 1], atol=1e-15)
                lo = scene.links[link]
                fast = [(np.array(p), np.array(q)) for p, q in lo.poses]
                centre = np.array(lo.world_centre)
                tf = lo.coal_tfs[0]
                R_fast, t_fast = np.array(tf.getRotation()), np.array(tf.getTranslation())
                scene.place_link(link, *chain[j])
                for (p, q), (pr, qr) in zip(fast, lo.poses):
                    np.testing.assert_allclose(p, pr, atol=1e-15)
                    assert min(np.abs(q - np.array(qr)).max(), np.abs(q + np.array(qr)).max()) < 1e-14
                np.testing.assert_allclose(centre, lo.world_centre, atol=1e-15)
                np.testing.assert_allclose(R_fast, tf.getRotation(), atol=1e-14)
                np.testing.assert_allclose(t_fast, tf.getTranslation(), atol=1e-15)


def test_planar_acceleration_bound_holds_along_directions(solver):
    """|n . d^2 e / ds^2| <= |n_perp| sum_m cum_m^2 |x_m perp| (the planar step's sharper bound)."""
    from handgrasp_ros.spatial import quat_rotate

    rng = np.random.default_rng(5)
    h = 1e-4
    for f in solver.fingers.values():
        w = np.asarray(f.planar.chain.w)
        for j, cap in enumerate(f.planar.capsules):
            for e_local, Ap in zip(cap[1], f.planar.accel[j]):
                def e(x, f=f, j=j, e_local=e_local):
                    p, q = f.general.poses(x, j)[j]
                    return np.asarray(p) + np.asarray(quat_rotate(q, e_local))
                for s in np.linspace(h, 1.2, 25):
                    acc = (e(s + h) - 2.0 * e(s) + e(s - h)) / h**2
                    for _ in range(4):
                        n = rng.normal(size=3)
                        n /= np.linalg.norm(n)
                        perp = math.sqrt(max(0.0, 1.0 - float(n @ w) ** 2))
                        assert abs(float(n @ acc)) <= Ap * perp * (1.0 + 1e-4) + 1e-6


def test_planar_search_agrees_with_the_chain_search(kin, solver):
    chain = FirstContactSolver(kin)
    chain.planar = False
    ev_fast = ev_chain = 0
    for seed in range(25):
        obj = random_polyhedron(seed, 16, (0.03, 0.025, 0.02), offset=(0.08, 0.0, -0.045))
        a, b = solver.close_hand(obj), chain.close_hand(obj)
        for f in a.results:
            ra, rb = a.results[f], b.results[f]
            ev_fast += ra.evaluations
            ev_chain += rb.evaluations
            assert ra.status == rb.status and ra.first_link == rb.first_link
            if ra.s_contact is not None:
                assert abs(ra.s_contact - rb.s_contact) < 1e-3
                _assert_touch_not_penetrate(solver, solver.scene(obj), ra)
    assert ev_fast <= ev_chain


@pytest.mark.parametrize("x,z", [(0.10, -0.05), (0.09, -0.045), (0.11, -0.06)])
def test_non_convex_parts_coal_bvh_with_hull_bound(kin, x, z):
    """Non-convex parts: coal's BVH near the part, its convex hull's distance (a lower bound)
    farther: the same first contacts as python-fcl's BVH everywhere, certified clear before.
    (The Python search: the compiled one measures the triangles itself, see
    test_first_contact_compiled.)"""
    solver = FirstContactSolver(kin)
    solver.compiled = False
    obj = l_shape(_at([x, 0.0, z]))
    scene = solver.scene(obj)
    assert not scene.single_convex and scene.parts[0].coal_geometry is not None
    fcl_only = FirstContactSolver(kin, use_coal=False)
    a, b = solver.close_hand(obj), fcl_only.close_hand(obj)
    touched = 0
    for f in a.results:
        ra, rb = a.results[f], b.results[f]
        assert ra.status == rb.status and ra.first_link == rb.first_link
        if ra.s_contact is not None:
            touched += 1
            # python-fcl's BVH over-estimates separations by up to ~2e-5 m: a fold band
            assert abs(ra.s_contact - rb.s_contact) < 2e-3
            _assert_touch_not_penetrate(solver, solver.scene(obj), ra)
            _assert_clear_before(solver, solver.scene(obj), ra, 0.0)
    assert touched >= 2


def test_ycb_pear_closes_every_finger_certified(kin, solver, ycb_root):
    """The non-convex ~1000-face YCB pear placed under the open hand: all five fingers touch."""
    from handgrasp_ros.objects import load_ycb

    pear = load_ycb(ycb_root / "YcbPear", pose=_at([0.08, 0.0, -0.10]))
    hc = solver.close_hand(pear)
    scene = solver.scene(pear)
    assert all(r.status == CONTACT for r in hc.results.values())
    for r in hc.results.values():
        _assert_touch_not_penetrate(solver, scene, r)
        _assert_clear_before(solver, scene, r, 0.0, n=60)


def test_the_solver_cache_is_bounded(hand_config):
    """solver_for keeps the SOLVER_CACHE_SIZE most recently used solvers; an evicted hand is freed."""
    import gc
    import weakref

    from handgrasp_ros.contacts import SOLVER_CACHE_SIZE, search, solver_for

    search._SOLVERS.clear()
    kins = [HandKinematics(hand_config) for _ in range(SOLVER_CACHE_SIZE + 2)]
    solvers = [solver_for(k) for k in kins]
    assert len(search._SOLVERS) == SOLVER_CACHE_SIZE
    assert solver_for(kins[-1]) is solvers[-1]  # still cached
    solver_for(kins[2])  # used again: now the most recent
    solver_for(HandKinematics(hand_config))  # evicts the least recently used, kins[3]
    assert solver_for(kins[2]) is solvers[2]
    assert [e[0] for e in search._SOLVERS.values()][-1] is kins[2]
    assert all(e[0] is not kins[0] and e[0] is not kins[1] for e in search._SOLVERS.values())
    gone = weakref.ref(kins[0])
    first = weakref.ref(solvers[0])
    del kins[0], solvers[0]
    gc.collect()
    assert gone() is None and first() is None  # nothing in the cache holds an evicted hand
    new = solver_for(kins[0])  # (was kins[1]) evicted earlier: a fresh solver
    assert new is not solvers[0]
    search._SOLVERS.clear()
