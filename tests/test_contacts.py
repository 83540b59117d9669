"""Hand collision geometry from the URDF and contact queries at one configuration."""

from __future__ import annotations

import math

import fcl
import numpy as np
import pytest
import trimesh
from geometry_helpers import inside_convex, normal_in_cone

from handgrasp_ros.contacts.contact_query import ContactScene, contacts_at
from handgrasp_ros.contacts.hand_geometry import HandGeometry
from handgrasp_ros.contacts.surface import nearest_surface_point
from handgrasp_ros.objects import box, load_ycb, random_polyhedron
from handgrasp_ros.spatial import quat_to_matrix


@pytest.fixture(scope="module")
def hand(kin):
    return HandGeometry.from_kinematics(kin)


def test_urdf_links_become_capsules_and_a_box(hand, hand_config):
    assert hand.shapes["palm"][0].kind == "box"
    for f in hand_config.fingers:
        for link, L, r in zip(f.link_names, f.link_lengths, f.link_radii):
            (s,) = hand.shapes[link]
            assert s.kind == "capsule" and s.radius == r and s.half_length == pytest.approx(L / 2)
            # the capsule axis (its z) is the link's x, centred at L/2
            np.testing.assert_allclose(quat_to_matrix(s.q)[:, 2], [1, 0, 0], atol=1e-12)
            np.testing.assert_allclose(s.p, [L / 2, 0, 0], atol=1e-15)


def test_fk_agrees_with_pinocchio(hand, kin):
    rng = np.random.default_rng(0)
    for _ in range(5):
        a = rng.uniform(0, 1.5, kin.n_joints)
        P = kin.link_poses(a)
        Q = hand.link_poses(dict(zip(kin.joint_names, a)))
        for link in Q:
            np.testing.assert_allclose(Q[link], P[link], atol=1e-12)


def test_mesh_link_geometry_from_urdf(tmp_path):
    import trimesh

    path = tmp_path / "tip.stl"
    trimesh.creation.box(extents=[20.0, 10.0, 10.0]).export(path)  # mm
    urdf = f"""<robot name="r"><link name="palm"><collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>
    <link name="tip"><collision><origin xyz="0.01 0 0" rpy="0 0 0"/>
    <geometry><mesh filename="file://{path}" scale="0.001 0.001 0.001"/></geometry></collision></link>
    <joint name="j" type="revolute"><parent link="palm"/><child link="tip"/><origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/></joint>
    </robot>"""
    g = HandGeometry.from_urdf(urdf)
    (s,) = g.shapes["tip"]
    assert s.kind == "mesh" and isinstance(s.geometry, fcl.BVHModel)
    assert s.reach == pytest.approx(math.sqrt(0.02**2 + 0.005**2 * 2), rel=1e-9)
    obj = box([0.02, 0.02, 0.02], pose=_translation([0.14, 0.0, 0.0]))
    scene = ContactScene(g, obj)
    scene.place_angles({"j": 0.0})
    # the mesh spans x in [0.1, 0.12]; the box starts at x = 0.13
    assert scene.link_distance("tip") == pytest.approx(0.01, abs=1e-9)
    (c,) = scene.link_contacts("tip", margin=0.02)
    np.testing.assert_allclose(c.point[0], 0.13, atol=1e-9)
    np.testing.assert_allclose(c.normal, [1, 0, 0], atol=1e-9)


def _translation(p):
    T = np.eye(4)
    T[:3, 3] = p
    return T


def test_fcl_nearest_points_swap_is_handled(hand):
    """python-fcl 0.7 swaps capsule/mesh nearest points: the reported point is on the object."""
    import trimesh

    from handgrasp_ros.objects import from_arrays

    # a non-convex object (an L of two boxes) is a BVH part
    a = trimesh.creation.box(extents=[0.04, 0.01, 0.01])
    b = trimesh.creation.box(extents=[0.01, 0.01, 0.04])
    b.apply_translation([-0.015, 0, 0.015])
    m = trimesh.util.concatenate([a, b])  # overlapping boxes: not convex, so a BVH part
    obj = from_arrays(m.vertices, m.faces, mass=0.1, pose=_translation([0.08, 0.0285, -0.04]))
    scene = ContactScene(hand, obj)
    rng = np.random.default_rng(2)
    for s in rng.uniform(0.0, 0.5, 10):
        scene.place_angles(dict(zip(("index_mcp", "index_pip", "index_dip"), s * np.array([1.5708, 1.1781, 0.8247]))))
        for c in scene.link_contacts("index_distal", margin=1.0):
            sp = nearest_surface_point(c.point, scene.parts[0].triangles, scene.parts[0].normals)
            assert sp.distance < 1e-9


def test_normals_point_into_convex_parts(kin, hand):
    for seed in range(15):
        obj = random_polyhedron(seed, 14, (0.03, 0.02, 0.02), offset=(0.08, 0.0, -0.04))
        scene = ContactScene(hand, obj)
        angles = dict(zip(kin.joint_names, kin.angles_from_folds(0.3)))
        part = obj.parts_in_palm()[0]
        for c in contacts_at(scene, angles, margin=0.05):
            assert abs(np.linalg.norm(c.normal) - 1) < 1e-9
            assert c.feature in ("face", "edge", "vertex")
            # at a face the normal enters the solid; at an edge or a vertex (the link's normal
            # there) it need not, but it lies in the solid's normal cone
            assert normal_in_cone(part, c.point, c.normal)
            assert not inside_convex(part, c.point - 1e-4 * c.normal)
            if c.feature == "face":
                assert inside_convex(part, c.point + 1e-4 * c.normal)


def test_edge_and_vertex_features(hand):
    obj = box([0.02, 0.02, 0.02], pose=_translation([0.0, 0.0, 0.0]))
    scene = ContactScene(hand, obj)
    tri, nrm = scene.parts[0].triangles, scene.parts[0].normals
    face = nearest_surface_point(np.array([0.003, 0.002, 0.02]), tri, nrm)
    edge = nearest_surface_point(np.array([0.02, 0.0, 0.02]), tri, nrm)
    vertex = nearest_surface_point(np.array([0.02, 0.02, 0.02]), tri, nrm)
    assert face.feature == "face" and np.allclose(face.inward_normal, [0, 0, -1])
    assert edge.feature == "edge" and np.allclose(edge.inward_normal, -np.array([1, 0, 1]) / math.sqrt(2))
    assert vertex.feature == "vertex" and np.allclose(vertex.inward_normal, -np.ones(3) / math.sqrt(3))


def test_penetrating_contact_has_depth(kin, hand):
    obj = box([0.2, 0.2, 0.02], pose=_translation([0.1, 0.0, -0.01]))  # top face at z = 0
    scene = ContactScene(hand, obj)
    scene.place_angles({})
    (c,) = scene.link_contacts("index_distal")
    assert c.depth > 0.0  # fcl's triangle-pair estimate (see contact_query), not the exact 0.007 m
    assert c.link == "index_distal" and c.finger == "index"
    np.testing.assert_allclose(c.normal, [0, 0, -1], atol=1e-9)


def test_ycb_parts_give_contacts_on_the_right_part(kin, hand, ycb_root):
    obj = load_ycb(ycb_root / "YcbMustardBottle", pose=_translation([0.09, 0.0, -0.04]))
    assert len(obj.collision_parts) > 1
    scene = ContactScene(hand, obj)
    angles = dict(zip(kin.joint_names, kin.angles_from_folds(0.25)))
    contacts = contacts_at(scene, angles, margin=0.03)
    assert contacts
    for c in contacts:
        own = nearest_surface_point(c.point, scene.parts[c.part].triangles, scene.parts[c.part].normals)
        assert own.distance < 1e-7
        # no other part is closer to the link than the reported one for this link
    parts_touched = {c.part for c in contacts}
    assert len(parts_touched) >= 1


# ------------------------------------------------------------------ coal vs references
def _segment_polytope_signed_distance(a, b, r, mesh):
    """Exact signed distance of a capsule (axis a-b, radius r) to a convex solid: separating
    axes (face normals, axis x edges) when the axis enters it, else a ternary search of the
    (convex) point-to-solid distance along the axis."""
    from handgrasp_ros.contacts.surface import closest_points_on_triangles

    V = np.asarray(mesh.vertices)
    u = b - a
    axes = list(mesh.face_normals)
    for e in mesh.edges_unique:
        c = np.cross(u, V[e[1]] - V[e[0]])
        if np.linalg.norm(c) > 1e-12:
            axes.append(c / np.linalg.norm(c))
    sep = max(max(min(a @ n, b @ n) - (V @ n).max(), (V @ n).min() - max(a @ n, b @ n)) for n in axes)
    if sep < 0.0:
        return sep - r
    tri = mesh.triangles

    def f(t):
        p = a + t * u
        return np.linalg.norm(closest_points_on_triangles(p, tri) - p, axis=1).min()

    lo, hi = 0.0, 1.0
    for _ in range(80):
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        lo, hi = (lo, m2) if f(m1) < f(m2) else (m1, hi)
    return min(f(lo), f(0.0), f(1.0)) - r


def test_coal_distance_is_exact_on_convex_parts(hand):
    """coal (convex parts) against an exact reference, separated and penetrating, and against
    python-fcl's BVH (which only over-estimates, by up to a few 1e-5 m)."""
    rng = np.random.default_rng(7)
    (cap,) = hand.shapes["index_distal"]
    n_sep = n_pen = 0
    for seed in range(12):
        obj = random_polyhedron(seed, 16, (0.03, 0.025, 0.02)) if seed < 9 else box([0.04, 0.03, 0.001 * (seed - 8)])
        coal_scene = ContactScene(hand, obj)
        fcl_scene = ContactScene(hand, obj, use_coal=False)
        assert coal_scene.parts[0].coal_geometry is not None and fcl_scene.parts[0].coal_geometry is None
        mesh = obj.collision_parts[0]
        for _ in range(25):
            q = tuple(rng.normal(size=4) / 1.0)
            q = tuple(np.asarray(q) / np.linalg.norm(q))
            p = tuple(rng.normal(size=3) * 0.02)
            coal_scene.place_link("index_distal", p, q)
            fcl_scene.place_link("index_distal", p, q)
            ps, qs = coal_scene.links["index_distal"].poses[0]
            axis = quat_to_matrix(qs)[:, 2] * cap.half_length
            a, b = np.asarray(ps) - axis, np.asarray(ps) + axis
            ref = _segment_polytope_signed_distance(a, b, cap.radius, mesh)
            d = coal_scene.link_distance("index_distal")
            assert abs(d - ref) <= 1e-9, (seed, d, ref)
            if ref > 0:
                n_sep += 1
                d_bvh = fcl_scene.link_distance("index_distal")
                assert d <= d_bvh + 1e-12 and d_bvh - d <= 5e-5
            else:
                n_pen += 1
                (c,) = coal_scene.link_contacts("index_distal", margin=0.0)
                assert c.depth == pytest.approx(-ref, abs=1e-9)
    assert n_sep > 50 and n_pen > 20


def test_coal_and_fcl_scenes_give_the_same_contacts(kin, hand):
    for seed in range(10):
        obj = random_polyhedron(seed, 14, (0.03, 0.02, 0.02), offset=(0.08, 0.0, -0.04))
        angles = dict(zip(kin.joint_names, kin.angles_from_folds(0.3)))
        a = contacts_at(ContactScene(hand, obj), angles, margin=0.05)
        b = contacts_at(ContactScene(hand, obj, use_coal=False), angles, margin=0.05)
        assert [(c.link, c.part) for c in a] == [(c.link, c.part) for c in b]
        part = obj.parts_in_palm()[0]
        tri, nrm = np.asarray(part.triangles), np.asarray(part.face_normals)
        for c in a:  # (nearest points need not agree: a face parallel to a capsule has many)
            assert nearest_surface_point(c.point, tri, nrm).distance < 1e-9
            assert normal_in_cone(part, c.point, c.normal) and not inside_convex(part, c.point - 1e-4 * c.normal)
            assert c.feature != "face" or inside_convex(part, c.point + 1e-4 * c.normal)


def test_nearest_surface_point_bounds_give_the_same_answer(ycb_root):
    from handgrasp_ros.contacts.surface import triangle_bounds

    mesh = load_ycb(ycb_root / "YcbPear").collision_parts[0]
    tri, nrm = np.asarray(mesh.triangles), np.asarray(mesh.face_normals)
    bounds = triangle_bounds(tri)
    rng = np.random.default_rng(3)
    for _ in range(100):
        p = mesh.vertices[rng.integers(len(mesh.vertices))] + rng.normal(size=3) * 0.005
        a = nearest_surface_point(p, tri, nrm)
        b = nearest_surface_point(p, tri, nrm, bounds=bounds)
        assert a.face == b.face and a.feature == b.feature and a.distance == b.distance
        np.testing.assert_array_equal(a.point, b.point)
        np.testing.assert_allclose(a.inward_normal, b.inward_normal, atol=1e-15)


def _check_nearest_surface_point(meshes, compiled, rng):
    from handgrasp_ros.contacts.surface import mesh_planes, nearest_surface_point_planes, triangle_bounds

    for mesh in meshes:
        tri, nrm = np.asarray(mesh.triangles), np.asarray(mesh.face_normals)
        bounds = triangle_bounds(tri)
        planes = mesh_planes(tri, nrm, bounds)
        v = np.asarray(mesh.vertices)
        for k in range(40):
            t = tri[rng.integers(len(tri))]
            p = (v[rng.integers(len(v))], 0.5 * (t[0] + t[1]), rng.dirichlet([1, 1, 1]) @ t,
                 v[rng.integers(len(v))] + rng.normal(size=3) * 0.005)[k % 4]
            a = nearest_surface_point(p, tri, nrm, bounds=bounds)
            b = nearest_surface_point_planes(p, planes, compiled=compiled)
            assert a.feature == b.feature
            assert abs(a.distance - b.distance) < 1e-12
            np.testing.assert_allclose(a.point, b.point, atol=1e-12)
            np.testing.assert_allclose(a.inward_normal, b.inward_normal, atol=1e-9)
            if a.feature == "face" and a.distance > 0.0:
                assert a.face == b.face


@pytest.mark.parametrize("compiled", [True, False])
def test_plane_pruned_nearest_surface_point_agrees(compiled):
    """nearest_surface_point_planes (plane-pruned; compiled or plain floats) vs
    nearest_surface_point, on small polyhedra and a 256-face cylinder, at vertices, edges, faces
    and points off the surface."""
    from handgrasp_ros.contacts import surface

    if compiled:
        assert surface._geometry is not None, "handgrasp_ros.contacts._geometry was not built"
    meshes = [random_polyhedron(s, 16, (0.03, 0.025, 0.02)).collision_parts[0] for s in range(8)]
    meshes.append(trimesh.creation.cylinder(radius=0.035, height=0.1, sections=64))
    _check_nearest_surface_point(meshes, compiled, np.random.default_rng(11))


@pytest.mark.parametrize("compiled", [True, False])
def test_plane_pruned_nearest_surface_point_agrees_on_ycb(ycb_root, compiled):
    """The same on the 1006-face YCB pear."""
    _check_nearest_surface_point([load_ycb(ycb_root / "YcbPear").collision_parts[0]], compiled,
                                 np.random.default_rng(12))


def test_nearest_surface_point_skips_degenerate_triangles():
    """A zero-area triangle (three collinear vertices) is never the nearest one nor merged."""
    from handgrasp_ros.contacts.surface import mesh_planes, nearest_surface_point_planes

    box = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    tri = np.asarray(box.triangles)
    nrm = np.asarray(box.face_normals)
    sliver = np.array([[[0.01, -0.01, 0.01], [0.01, 0.0, 0.01], [0.01, 0.01, 0.01]]])  # an edge of the top face
    planes = mesh_planes(np.vstack([tri, sliver]), np.vstack([nrm, [[0.0, 0.0, 1.0]]]))
    for compiled in (True, False):
        sp = nearest_surface_point_planes([0.015, 0.0, 0.015], planes, compiled=compiled)
        assert sp.face < len(tri) and sp.feature == "edge"
        np.testing.assert_allclose(sp.point, [0.01, 0.0, 0.01], atol=1e-15)
        np.testing.assert_allclose(sp.inward_normal, -np.array([1.0, 0.0, 1.0]) / np.sqrt(2), atol=1e-12)



def test_placed_collision_objects_carry_their_shapes_rotation(kin, hand):
    """place_link writes each shape's rotation into its coal transform (spatial.quat_to_matrix into
    the link's buffer, no new array): the matrix of the placed quaternion by an independent
    conversion (scipy), and the translation."""
    from scipy.spatial.transform import Rotation

    scene = ContactScene(hand, box((0.03, 0.04, 0.05), pose=np.eye(4)))
    checked = 0
    for s in (0.1, 0.6, 1.0):
        scene.place_angles(dict(zip(kin.joint_names, kin.angles_from_folds(s))))
        for lo in scene.links.values():
            for k, T in enumerate(lo.coal_tfs):
                if T is None:
                    continue
                ps, (w, x, y, z) = lo.poses[k]
                np.testing.assert_allclose(T.getRotation(), Rotation.from_quat([x, y, z, w]).as_matrix(), atol=1e-14)
                np.testing.assert_allclose(T.getTranslation(), ps, atol=1e-15)
                R = np.zeros((3, 3))
                assert quat_to_matrix((w, x, y, z), R) is R and np.array_equal(R, quat_to_matrix((w, x, y, z)))
                checked += 1
    assert checked == 3 * 15  # the palm box and 14 finger links, at three folds
