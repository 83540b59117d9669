"""Tests of the object core (handgrasp_ros.objects): primitives, polyhedra, mesh files, YCB, specs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from handgrasp_ros.exceptions import ObjectError
from handgrasp_ros.objects import (
    GraspObject,
    box,
    capsule,
    cylinder,
    from_arrays,
    load_mesh,
    load_object,
    load_ycb,
    parse_object_string,
    pose_from_position_rpy,
    random_polyhedron,
    sphere,
)

# The Raptor STLs are CC BY-NC: never shipped; the tests on them run only beside that data folder.
RAPTOR = (Path(__file__).resolve().parents[2] / "shared" / "data" / "raptor_hand").resolve()
YCB = Path(__file__).resolve().parents[1] / "data" / "ycb"  # shipped (CC BY 4.0)

needs_raptor = pytest.mark.skipif(
    not RAPTOR.is_dir(),
    reason=f"Raptor STLs absent: {RAPTOR} (CC BY-NC, not redistributed with the repo)",
)


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def posed(x: float, y: float, z: float, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    return pose_from_position_rpy((x, y, z), rpy)


# ---------------------------------------------------------------------- primitives
def test_box_volume_mass_exact():
    b = box([0.05, 0.04, 0.08])
    assert b.volume == pytest.approx(0.05 * 0.04 * 0.08, rel=1e-12)
    assert b.mass == pytest.approx(1000.0 * 0.05 * 0.04 * 0.08, rel=1e-12)
    assert b.kind == "box"
    assert np.allclose(b.collision_parts[0].extents, [0.05, 0.04, 0.08])


def test_cylinder_sphere_capsule_within_half_percent():
    r, h = 0.035, 0.1
    c = cylinder(r, h)
    assert rel(c.volume, math.pi * r**2 * h) < 0.005
    assert rel(c.mass, 1000.0 * math.pi * r**2 * h) < 0.005
    # axis along z
    assert np.allclose(c.collision_parts[0].extents, [2 * r, 2 * r, h], rtol=1e-6)
    s = sphere(0.03)
    assert rel(s.volume, 4 / 3 * math.pi * 0.03**3) < 0.005
    k = capsule(0.02, 0.06)
    assert rel(k.volume, math.pi * 0.02**2 * 0.06 + 4 / 3 * math.pi * 0.02**3) < 0.005
    assert k.collision_parts[0].extents[2] == pytest.approx(0.06 + 2 * 0.02, rel=1e-6)
    for obj in (c, s, k):
        assert obj.all_watertight
        assert np.allclose(obj.centroid, 0.0, atol=1e-9)


def test_density_times_volume_and_explicit_mass_wins():
    b = box([0.1, 0.1, 0.1], density=500.0)
    assert b.mass == pytest.approx(0.5)
    assert box([0.1, 0.1, 0.1], density=500.0, mass=0.123).mass == pytest.approx(0.123)
    assert sphere(0.03, mass=0.2).mass == pytest.approx(0.2)
    # mass 0 means "from density"
    assert box([0.1, 0.1, 0.1], mass=0.0).mass == pytest.approx(1.0)


def test_posed_box_centroid_in_palm_is_pose_translation():
    T = posed(0.01, -0.02, 0.05, (0.3, -0.2, 1.1))
    b = box([0.05, 0.05, 0.08], pose=T)
    assert np.allclose(b.centroid_palm, [0.01, -0.02, 0.05])
    moved = b.parts_in_palm()
    assert np.allclose(moved[0].center_mass, [0.01, -0.02, 0.05])
    assert b.parts_in_palm() is moved  # cached
    # object-frame geometry untouched
    assert np.allclose(b.collision_parts[0].center_mass, 0.0)


def test_with_pose_and_cache_follows_pose():
    b = box([0.02, 0.02, 0.02])
    b2 = b.with_pose(posed(0.1, 0, 0))
    assert b2 is not b and np.allclose(b.centroid_palm, 0.0)
    assert np.allclose(b2.centroid_palm, [0.1, 0, 0])
    assert np.allclose(b2.parts_in_palm()[0].center_mass, [0.1, 0, 0])
    assert b2.mass == b.mass and b2.collision_parts[0] is b.collision_parts[0]
    first = b2.parts_in_palm()
    b2.pose[:3, 3] = [0.0, 0.2, 0.0]  # in-place change invalidates the cache
    assert np.allclose(b2.parts_in_palm()[0].center_mass, [0, 0.2, 0])
    assert b2.parts_in_palm() is not first


def test_characteristic_length_is_bounding_sphere_radius():
    b = box([0.02, 0.04, 0.06])
    assert b.characteristic_length == pytest.approx(0.5 * math.sqrt(0.02**2 + 0.04**2 + 0.06**2))
    assert sphere(0.03).characteristic_length == pytest.approx(0.03, rel=1e-6)


def test_pose_rpy_convention():
    r, p, y = 0.1, -0.4, 0.7
    T = pose_from_position_rpy((1, 2, 3), (r, p, y))

    def rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    assert np.allclose(T[:3, :3], rz(y) @ ry(p) @ rx(r))
    assert np.allclose(T[:3, 3], [1, 2, 3])


def test_bad_pose_rejected():
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(ObjectError, match="pose"):
        box([0.1, 0.1, 0.1], pose=bad)
    with pytest.raises(ObjectError, match="4x4"):
        box([0.1, 0.1, 0.1], pose=np.eye(3))


def test_primitive_bad_dimensions():
    with pytest.raises(ObjectError, match="radius"):
        sphere(-0.01)
    with pytest.raises(ObjectError, match="box size"):
        box([0.1, 0.1])
    with pytest.raises(ObjectError, match="density"):
        box([0.1, 0.1, 0.1], density=0.0)
    with pytest.raises(ObjectError, match="mass"):
        box([0.1, 0.1, 0.1], mass=float("nan"))


# ---------------------------------------------------------------------- polyhedron
def test_polyhedron_deterministic_per_seed():
    a = random_polyhedron(7)
    b = random_polyhedron(7)
    c = random_polyhedron(8)
    assert np.array_equal(a.collision_parts[0].vertices, b.collision_parts[0].vertices)
    assert np.array_equal(a.collision_parts[0].faces, b.collision_parts[0].faces)
    va, vc = a.collision_parts[0].vertices, c.collision_parts[0].vertices
    assert va.shape != vc.shape or not np.allclose(va, vc)


def test_polyhedron_convex_watertight_positive_volume():
    for seed in range(5):
        p = random_polyhedron(seed, n_points=12)
        hull = p.collision_parts[0]
        assert hull.is_watertight and hull.is_convex
        assert p.volume > 0
        assert p.mass == pytest.approx(1000.0 * p.volume)
        # inside the sampling box
        assert np.all(np.abs(hull.vertices + p.centroid) <= np.array([0.03, 0.02, 0.02]) * 2 + 1e-12)
        # object frame centred on the hull
        assert np.allclose(p.centroid, 0.0, atol=1e-12)


def test_polyhedron_offset_goes_into_pose_and_params():
    p0 = random_polyhedron(3)
    p = random_polyhedron(3, offset=(0.01, 0.02, 0.03))
    assert np.allclose(p.centroid_palm, [0.01, 0.02, 0.03])
    assert np.array_equal(p.collision_parts[0].vertices, p0.collision_parts[0].vertices)
    big = random_polyhedron(3, n_points=40, scale=0.05)
    assert len(big.collision_parts[0].vertices) > len(p0.collision_parts[0].vertices)
    assert np.max(big.collision_parts[0].extents) > np.max(p0.collision_parts[0].extents)


def test_polyhedron_bad_args():
    with pytest.raises(ObjectError, match="n_points"):
        random_polyhedron(1, n_points=3)
    with pytest.raises(ObjectError, match="seed"):
        random_polyhedron("7")  # type: ignore[arg-type]


# ---------------------------------------------------------------------- mesh files
def write_obj_parts(path: Path, n_parts: int, spacing: float = 0.1) -> None:
    """An OBJ with one closed cube per `o` block, global vertex indices (like V-HACD output)."""
    cube = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    lines = []
    offset = 0
    for i in range(n_parts):
        lines.append(f"o part_{i}")
        for v in cube.vertices + [i * spacing, 0, 0]:
            lines.append(f"v {v[0]:.6f} {v[1]:.6f} {v[2]:.6f}")
        for f in cube.faces + 1 + offset:
            lines.append(f"f {f[0]} {f[1]} {f[2]}")
        offset += len(cube.vertices)
    path.write_text("\n".join(lines) + "\n")


def test_obj_with_several_o_blocks_is_several_parts(tmp_path):
    f = tmp_path / "decomp.obj"
    write_obj_parts(f, 3)
    obj = load_mesh(f)
    assert len(obj.collision_parts) == 3
    # parts in file order
    assert [round(float(q.center_mass[0]), 6) for q in obj.collision_parts] == [0.0, 0.1, 0.2]
    assert obj.all_watertight
    assert obj.volume == pytest.approx(3 * 0.02**3, rel=1e-9)
    assert obj.mass == pytest.approx(1000 * 3 * 0.02**3, rel=1e-9)
    # volume-weighted centroid of equal cubes at x = 0, 0.1, 0.2
    assert np.allclose(obj.centroid, [0.1, 0, 0], atol=1e-9)
    assert obj.name == "decomp"


def test_mesh_scale_and_visual_separate(tmp_path):
    col = tmp_path / "col.stl"
    trimesh.creation.box(extents=[20.0, 10.0, 5.0]).export(col)  # millimetres
    vis = tmp_path / "vis.obj"
    trimesh.creation.icosphere(subdivisions=2, radius=15.0).export(vis)
    obj = load_mesh(col, scale=0.001, visual_path=vis)
    assert np.allclose(obj.collision_parts[0].extents, [0.02, 0.01, 0.005])
    assert obj.visual is not None and obj.visual is not obj.collision_parts[0]
    assert len(obj.visual.faces) == 320  # the sphere, not the box
    assert np.allclose(obj.visual.extents, 0.03, rtol=1e-3)  # visual scaled too
    assert obj.volume == pytest.approx(0.02 * 0.01 * 0.005)


@needs_raptor
def test_raptor_stl_mm_scaled_to_metres():
    obj = load_mesh(RAPTOR / "Proximal_Phalange_2.1.stl", scale=0.001, mass=0.004)
    ext = obj.collision_parts[0].extents
    assert np.allclose(ext, [0.035, 0.011, 0.015], atol=5e-4)
    assert obj.all_watertight and obj.volume > 0
    assert obj.mass == pytest.approx(0.004)
    assert 0.01 < obj.characteristic_length < 0.03


YCB_TABLE = {
    "YcbBanana": (6, 0.066),
    "YcbChipsCan": (1, 0.205),
    "YcbHammer": (9, 0.665),
    "YcbMediumClamp": (33, 0.059),
    "YcbMustardBottle": (4, 0.603),
    "YcbPowerDrill": (9, 0.895),
    "YcbScissors": (14, 0.082),
}


@pytest.mark.parametrize("folder", sorted(YCB_TABLE))
def test_ycb_parts_and_masses(folder):
    n_parts, mass = YCB_TABLE[folder]
    obj = load_ycb(YCB / folder, with_visual=False)
    assert len(obj.collision_parts) == n_parts
    assert obj.mass == pytest.approx(mass)
    assert obj.all_watertight
    assert obj.name == folder and obj.kind == "ycb"


def test_ycb_visual_separate_from_collision(tmp_path):
    # The scanned visual meshes are not shipped: a YCB folder with a 20480-face stand-in
    import shutil

    banana = tmp_path / "YcbBanana"
    shutil.copytree(YCB / "YcbBanana", banana)
    trimesh.creation.icosphere(subdivisions=5, radius=0.05).export(banana / "textured_simple_reoriented.obj")
    obj = load_ycb(banana)
    assert obj.visual is not None
    assert len(obj.visual.faces) > 10000
    assert sum(len(p.faces) for p in obj.collision_parts) == 160
    # the centroid comes from the collision parts, inside their bounds
    lo = np.min([p.bounds[0] for p in obj.collision_parts], axis=0)
    hi = np.max([p.bounds[1] for p in obj.collision_parts], axis=0)
    assert np.all(obj.centroid > lo) and np.all(obj.centroid < hi)
    assert load_ycb(YCB / "YcbHammer").visual is None  # no visual file in that folder
    assert load_ycb(banana, mass=0.5, with_visual=False).mass == 0.5
    assert load_ycb(banana, with_visual=False).visual is None


# ---------------------------------------------------------------------- mesh errors
def test_error_missing_file(tmp_path):
    with pytest.raises(ObjectError, match="does not exist"):
        load_mesh(tmp_path / "nope.stl")


def test_error_empty_file(tmp_path):
    f = tmp_path / "empty.stl"
    f.write_bytes(b"")
    with pytest.raises(ObjectError, match="empty"):
        load_mesh(f)
    g = tmp_path / "nofaces.obj"
    g.write_text("# only a comment\nv 0 0 0\n")
    with pytest.raises(ObjectError, match="no triangles"):
        load_mesh(g)


def test_error_text_file(tmp_path):
    for suffix in (".stl", ".obj", ".ply"):
        f = tmp_path / f"notes{suffix}"
        f.write_text("this is not a mesh\njust some words\n")
        with pytest.raises(ObjectError) as err:
            load_mesh(f)
        assert str(f) in str(err.value)
        assert "no triangles" in str(err.value) or "not a readable" in str(err.value)
    with pytest.raises(ObjectError, match="unsupported format"):
        (tmp_path / "notes.txt").write_text("hello")
        load_mesh(tmp_path / "notes.txt")


def test_error_flat_mesh(tmp_path):
    f = tmp_path / "flat.obj"
    f.write_text("v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 4\n")
    with pytest.raises(ObjectError, match="zero volume"):
        load_mesh(f, mass=0.1)
    with pytest.raises(ObjectError, match="zero volume"):
        from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 1, 2], [0, 2, 1], [1, 3, 2], [1, 2, 3]])


def test_error_nan_vertex(tmp_path):
    f = tmp_path / "nan.obj"
    f.write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    with pytest.raises(ObjectError, match="NaN"):
        load_mesh(f)
    with pytest.raises(ObjectError, match="NaN"):
        from_arrays([[0, 0, 0], [1, 0, 0], [np.inf, 1, 0], [0, 0, 1]], [[0, 1, 2]])


def test_non_watertight_needs_mass(tmp_path):
    cube = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    open_faces = cube.faces[:-2]  # one side missing
    with pytest.raises(ObjectError, match="mass .*required|a mass"):
        from_arrays(cube.vertices, open_faces)
    f = tmp_path / "open.stl"
    trimesh.Trimesh(cube.vertices, open_faces).export(f)
    with pytest.raises(ObjectError, match="not watertight"):
        load_mesh(f)
    obj = load_mesh(f, mass=0.05)
    assert obj.mass == 0.05 and not obj.all_watertight
    # centroid: convex hull of the vertices, here the cube centre
    assert np.allclose(obj.centroid, 0.0, atol=1e-12)


def test_from_arrays_ok_and_bad_index():
    cube = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    obj = from_arrays(cube.vertices, cube.faces.astype(np.uint32), density=2000.0, pose=posed(0, 0, 0.1))
    assert obj.mass == pytest.approx(2000 * 0.02**3)
    assert np.allclose(obj.centroid_palm, [0, 0, 0.1])
    bad = cube.faces.copy()
    bad[3, 1] = 8
    with pytest.raises(ObjectError, match="index 8 out of range"):
        from_arrays(cube.vertices, bad)
    with pytest.raises(ObjectError, match="triangles must have shape"):
        from_arrays(cube.vertices, [[0, 1]])
    with pytest.raises(ObjectError, match="vertices must have shape"):
        from_arrays(np.zeros((4, 2)), [[0, 1, 2]])


# ---------------------------------------------------------------------- spec strings
@pytest.mark.parametrize(
    "text, expected",
    [
        ("cylinder:radius=0.035,length=0.1", {"shape": "cylinder", "radius": 0.035, "length": 0.1}),
        ("box:size=0.05x0.05x0.08", {"shape": "box", "size": [0.05, 0.05, 0.08]}),
        ("sphere:radius=0.03", {"shape": "sphere", "radius": 0.03}),
        ("polyhedron:seed=7", {"shape": "polyhedron", "seed": 7}),
        ("polyhedron:seed=7,n_points=20", {"shape": "polyhedron", "seed": 7, "n_points": 20}),
        ("capsule:radius=0.02,length=0.05,mass=0.1", {"shape": "capsule", "radius": 0.02, "length": 0.05, "mass": 0.1}),
        ("parts/finger.stl", {"shape": "mesh", "mesh_path": "parts/finger.stl"}),
        ("mesh:finger.stl,mesh_scale=0.001", {"shape": "mesh", "mesh_path": "finger.stl", "mesh_scale": 0.001}),
        ("ycb:YcbMasterChefCan", {"shape": "ycb", "mesh_path": "YcbMasterChefCan"}),
    ],
)
def test_parse_object_string(text, expected):
    got = parse_object_string(text)
    assert got == expected
    assert type(got.get("seed", 0)) is int


def test_parse_ycb_under_root():
    assert parse_object_string("ycb:YcbBanana", ycb_root="/data/ycb") == {
        "shape": "ycb", "mesh_path": str(Path("/data/ycb") / "YcbBanana")
    }


def test_parse_object_string_errors():
    with pytest.raises(ObjectError, match="unknown shape 'cone'"):
        parse_object_string("cone:radius=0.1")
    with pytest.raises(ObjectError, match="'radius'.*not a number"):
        parse_object_string("sphere:radius=abc")
    with pytest.raises(ObjectError, match="unknown field 'raduis'"):
        parse_object_string("sphere:raduis=0.1")
    with pytest.raises(ObjectError, match="pose separately"):
        parse_object_string("sphere:radius=0.1,position=0x0x0.1")


# ---------------------------------------------------------------------- load_object
def test_load_object_each_primitive_shape():
    T_pos = [0.01, 0.02, 0.1]
    cases = {
        "cylinder:radius=0.035,length=0.1": math.pi * 0.035**2 * 0.1,
        "box:size=0.05x0.05x0.08": 0.05 * 0.05 * 0.08,
        "sphere:radius=0.03": 4 / 3 * math.pi * 0.03**3,
        "capsule:radius=0.02,length=0.05": math.pi * 0.02**2 * 0.05 + 4 / 3 * math.pi * 0.02**3,
    }
    for text, vol in cases.items():
        spec = parse_object_string(text)
        spec.update(position=T_pos, orientation_rpy=[0.0, 0.5, 0.0], density=800.0)
        obj = load_object(spec)
        assert obj.kind == spec["shape"]
        assert rel(obj.volume, vol) < 0.005
        assert obj.mass == pytest.approx(800.0 * obj.volume)
        assert np.allclose(obj.centroid_palm, T_pos)
    poly = load_object({"shape": "polyhedron", "seed": 7, "n_points": 20, "position": T_pos, "mass": 0.05})
    assert np.array_equal(poly.collision_parts[0].vertices, random_polyhedron(7, 20).collision_parts[0].vertices)
    assert poly.mass == 0.05 and np.allclose(poly.centroid_palm, T_pos)
    assert load_object({"shape": "polyhedron", "seed": 7, "scale": 0.01}).characteristic_length < 0.02


def test_load_object_mesh_relative_to_base_dir(tmp_path):
    write_obj_parts(tmp_path / "two.obj", 2)
    obj = load_object({"shape": "mesh", "mesh_path": "two.obj", "mesh_scale": 1.0, "mass": 0.0,
                       "visual_mesh_path": ""}, base_dir=tmp_path)
    assert len(obj.collision_parts) == 2 and obj.visual is None
    assert obj.mass == pytest.approx(1000 * 2 * 0.02**3)


def test_ycb_bare_folder_name_resolves_to_the_shipped_objects(tmp_path, monkeypatch):
    """mesh_path: YcbTennisBall from any working directory: the copy in data/ycb (its urdf mass)."""
    monkeypatch.chdir(tmp_path)
    obj = load_object({"shape": "ycb", "mesh_path": "YcbTennisBall"})
    assert obj.mass == pytest.approx(0.058)
    assert sum(len(p.faces) for p in obj.collision_parts) == 624
    (tmp_path / "YcbTennisBall").mkdir()  # a folder where given wins (then it lacks the mesh)
    with pytest.raises(ObjectError, match="missing collision_vhacd.obj"):
        load_object({"shape": "ycb", "mesh_path": "YcbTennisBall"})


def test_load_object_ycb_via_string():
    obj = load_object(parse_object_string("ycb:YcbMustardBottle", ycb_root=YCB))
    assert len(obj.collision_parts) == 4 and obj.mass == pytest.approx(0.603)
    assert obj.visual is None  # the shipped folders hold the collision meshes only


def test_load_object_ignores_irrelevant_declared_fields():
    # a node declares every parameter with a default; only the chosen shape's fields matter
    spec = {"shape": "sphere", "radius": 0.03, "size": [0.0, 0.0, 0.0], "length": 0.0, "seed": 0,
            "n_points": 12, "scale": [0.03, 0.02, 0.02], "mesh_path": "", "mesh_scale": 1.0,
            "visual_mesh_path": "", "mass": 0.0, "density": 1000.0, "position": [0.0, 0.0, 0.0],
            "orientation_rpy": [0.0, 0.0, 0.0], "name": ""}
    assert load_object(spec).kind == "sphere"


def test_load_object_errors():
    with pytest.raises(ObjectError, match="unknown shape 'cone'"):
        load_object({"shape": "cone"})
    with pytest.raises(ObjectError, match="'shape'.*required"):
        load_object({"radius": 0.1})
    with pytest.raises(ObjectError, match="'radius'.*required"):
        load_object({"shape": "sphere"})
    with pytest.raises(ObjectError, match="'length'.*required"):
        load_object({"shape": "cylinder", "radius": 0.03})
    with pytest.raises(ObjectError, match="'radius'.*must be a number"):
        load_object({"shape": "sphere", "radius": "0.03"})
    with pytest.raises(ObjectError, match="'size'.*3 numbers"):
        load_object({"shape": "box", "size": [0.1, 0.1]})
    with pytest.raises(ObjectError, match="'seed'.*integer"):
        load_object({"shape": "polyhedron", "seed": 7.5})
    with pytest.raises(ObjectError, match="'position'"):
        load_object({"shape": "sphere", "radius": 0.03, "position": [0.0, float("nan"), 0.0]})
    with pytest.raises(ObjectError, match="unknown field.*'raduis'"):
        load_object({"shape": "sphere", "raduis": 0.03})
    with pytest.raises(ObjectError, match="'mesh_path'.*required"):
        load_object({"shape": "mesh", "mesh_path": ""})
    with pytest.raises(ObjectError, match="does not exist"):
        load_object({"shape": "ycb", "mesh_path": "/nonexistent/YcbBanana"})


def test_graspobject_is_plain_dataclass():
    b = box([0.01, 0.01, 0.01])
    assert isinstance(b, GraspObject)
    with pytest.raises(ObjectError, match="mass"):
        GraspObject("x", b.collision_parts, None, -1.0, np.zeros(3))
