"""The object as node parameters: one declaration and reader shared by contact_node and grasp_node.

Parameter names are the flat spec keys of :func:`handgrasp_ros.objects.load_object`
(``shape``, ``size``, ``radius``, ``length``, ``seed``, ``n_points``, ``scale``, ``mesh_path``,
``mesh_scale``, ``mass``, ``density``, ``position``, ``orientation_rpy``, ``name``). Units: m,
rad, kg, kg/m^3; pose in the palm frame. Unset values mean "not given": ``shape: ""`` (no
object until one arrives on ``/grasp/object``), ``seed: -1``, ``radius``/``length``/``mass``
``0.0``, ``size`` all zeros. Vectors must be written as floats in YAML (``[0.065, 0.0, -0.052]``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from handgrasp_ros.objects import GraspObject, load_object

#: name -> default (its type is the parameter's ROS type).
OBJECT_PARAMETERS: dict[str, Any] = {
    "shape": "",
    "size": [0.0, 0.0, 0.0],
    "radius": 0.0,
    "length": 0.0,
    "seed": -1,
    "n_points": 12,
    "scale": [0.03, 0.02, 0.02],
    "mesh_path": "",
    "mesh_scale": 1.0,
    "mass": 0.0,
    "density": 1000.0,
    "position": [0.0, 0.0, 0.0],
    "orientation_rpy": [0.0, 0.0, 0.0],
    "name": "",
}


def declare_object_parameters(node) -> None:
    """Declare every object parameter on an rclpy node."""
    for name, default in OBJECT_PARAMETERS.items():
        node.declare_parameter(name, default)


def object_spec(node) -> dict[str, Any] | None:
    """The :func:`load_object` spec of the node's parameters; None when ``shape`` is empty."""
    return spec_from_values({name: node.get_parameter(name).value for name in OBJECT_PARAMETERS})


def spec_from_values(values: dict[str, Any]) -> dict[str, Any] | None:
    """The :func:`load_object` spec of parameter values (unset values dropped); None without a shape."""
    if not values["shape"]:
        return None
    spec: dict[str, Any] = {}
    for name, v in values.items():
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
