"""The object as node parameters: one set of descriptors shared by contact_node, grasp_node, rerun_node.

Parameter names are the flat spec keys of :func:`handgrasp_ros.objects.load_object`
(``shape``, ``size``, ``radius``, ``length``, ``seed``, ``n_points``, ``scale``, ``mesh_path``,
``mesh_scale``, ``mass``, ``density``, ``position``, ``orientation_rpy``, ``name``). Units: m,
rad, kg, kg/m^3; pose in the palm frame. Values that mean "not given": ``shape: ""`` (no
object until one arrives on ``/grasp/object``), ``seed: -1``, ``radius``/``length`` ``0.0``,
``size`` all zeros, ``mass: 0.0`` (density x volume). Vectors must be written as floats in
YAML (``[0.045, 0.0, -0.06]``).

The code defaults are the shipped configuration's default object (``config/handgrasp.yaml``,
``/**:`` section): the demo's cup, a 0.2 kg cylinder of radius 35 mm and length 100 mm, axis
along the palm y axis, under the palm in front of it, so that the thumb and the fingers close
on opposite sides; with gravity along -y (the hand held thumb up) it holds within the
wearer's fatigue-free limit.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from handgrasp_ros.nodes.parameters import Param
from handgrasp_ros.objects import GraspObject, load_object
from handgrasp_ros.objects.spec import SHAPES

#: The object parameters, code defaults = config/handgrasp.yaml's `/**:` section.
OBJECT_PARAMS: tuple[Param, ...] = (
    Param("shape", "cylinder", "object shape; empty: no object until /grasp/object arrives",
          choices=("",) + SHAPES),
    Param("size", [0.0, 0.0, 0.0], "box edge lengths x y z, m (all zeros: not given)", low=0.0, high=1.0, length=3),
    Param("radius", 0.035, "sphere / cylinder / capsule radius, m (0: not given)", low=0.0, high=1.0),
    Param("length", 0.10, "cylinder / capsule length, m (0: not given)", low=0.0, high=1.0),
    Param("seed", -1, "polyhedron random seed (-1: not given)", low=-1, high=2**31 - 1),
    Param("n_points", 12, "polyhedron: points of its convex hull", low=4, high=10000),
    Param("scale", [0.03, 0.02, 0.02], "polyhedron half-extents x y z, m", low=0.0, high=1.0, low_open=True, length=3),
    Param("mesh_path", "", "mesh file (STL / OBJ / PLY) or YCB object folder"),
    Param("mesh_scale", 1.0, "mesh units -> m", low=0.0, high=1e3, low_open=True),
    Param("mass", 0.2, "object mass, kg (0: density x volume)", low=0.0, high=100.0),
    Param("density", 1000.0, "density when mass is 0, kg/m^3", low=0.0, high=1e5, low_open=True),
    Param("position", [0.045, 0.0, -0.06], "object origin in the palm frame, m", low=-10.0, high=10.0, length=3),
    Param("orientation_rpy", [math.pi / 2, 0.0, 0.0], "object orientation in the palm frame, roll pitch yaw, rad",
          low=-2 * math.pi, high=2 * math.pi, length=3),
    Param("name", "", "object name (in the verdict and the viewer); empty: from the shape"),
)

#: name -> default (its type is the parameter's ROS type).
OBJECT_PARAMETERS: dict[str, Any] = {p.name: p.default for p in OBJECT_PARAMS}

#: name -> the value that means "not given" (to set a whole new object at run time: every
#: parameter the new spec leaves out goes back to this, not to the default cup's value).
OBJECT_UNSET: dict[str, Any] = {**OBJECT_PARAMETERS, "shape": "", "radius": 0.0, "length": 0.0, "mass": 0.0,
                                "position": [0.0, 0.0, 0.0], "orientation_rpy": [0.0, 0.0, 0.0]}


def object_spec(node) -> dict[str, Any] | None:
    """The :func:`load_object` spec of the node's parameters; None when ``shape`` is empty."""
    return spec_from_values({name: node.get_parameter(name).value for name in OBJECT_PARAMETERS})


def spec_from_values(values: dict[str, Any]) -> dict[str, Any] | None:
    """The :func:`load_object` spec of parameter values (unset values dropped); None without a shape."""
    if not values["shape"]:
        return None
    spec: dict[str, Any] = {}
    for name, v in values.items():
        if name not in OBJECT_PARAMETERS:
            continue
        if isinstance(v, (list, tuple)) or type(v).__name__ == "array":
            v = [float(x) for x in v]
        if name == "seed" and v == -1:
            continue
        if name in ("radius", "length") and v == 0.0:
            continue
        if name == "size" and all(x == 0.0 for x in v):
            continue
        if v == "":
            continue
        spec[name] = v
    return spec


def object_from_parameters(node, base_dir: Path | str | None = None) -> GraspObject | None:
    """The object described by the node's parameters (None without a ``shape``).

    Raises :class:`~handgrasp_ros.exceptions.ObjectError` naming the parameter at fault.
    """
    spec = object_spec(node)
    if spec is None:
        return None
    return load_object(spec, Path(base_dir) if base_dir is not None else None)
