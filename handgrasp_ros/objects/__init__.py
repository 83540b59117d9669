"""Graspable objects: primitives, seeded random polyhedra, mesh files and YCB folders.

Pure Python (trimesh, numpy); no rclpy. Meshes are in each object's own frame (m); an
object's pose is ``T_palm_object`` (4x4). See :mod:`handgrasp_ros.objects.body` for the mass,
centre-of-mass and characteristic-length conventions and :mod:`handgrasp_ros.objects.spec`
for the shared parameter format.
"""

from handgrasp_ros.objects.body import DEFAULT_DENSITY, GraspObject
from handgrasp_ros.objects.mesh_file import from_arrays, load_mesh, read_collision_parts, read_visual_mesh
from handgrasp_ros.objects.polyhedron import random_polyhedron
from handgrasp_ros.objects.primitives import box, capsule, cylinder, sphere
from handgrasp_ros.objects.spec import SHAPES, load_object, parse_object_string, pose_from_position_rpy
from handgrasp_ros.objects.ycb import load_ycb, urdf_mass

__all__ = [
    "DEFAULT_DENSITY",
    "GraspObject",
    "SHAPES",
    "box",
    "capsule",
    "cylinder",
    "from_arrays",
    "load_mesh",
    "load_object",
    "load_ycb",
    "parse_object_string",
    "pose_from_position_rpy",
    "random_polyhedron",
    "read_collision_parts",
    "read_visual_mesh",
    "sphere",
    "urdf_mass",
]
