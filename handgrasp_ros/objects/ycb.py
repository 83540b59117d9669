"""Objects from a YCB folder as packaged for simulation (units: metres).

A folder holds ``model.urdf`` (the measured mass in ``<inertial><mass value=...>``),
``collision_vhacd.obj`` (a convex decomposition, one ``o`` block per part: the collision
parts) and optionally ``textured_simple_reoriented.obj`` (the scanned visual mesh, ~15k
faces, not watertight: display only, its volume is never used). All share one object frame.
The centre of mass is the volume-weighted centroid of the (watertight) collision parts.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from handgrasp_ros.exceptions import ObjectError
from handgrasp_ros.objects.body import GraspObject, check_positive, mass_given
from handgrasp_ros.objects.mesh_file import read_collision_parts, read_visual_mesh

COLLISION_FILE = "collision_vhacd.obj"
VISUAL_FILE = "textured_simple_reoriented.obj"
URDF_FILE = "model.urdf"


def urdf_mass(urdf_path: Path | str) -> float:
    """The mass (kg) in the first ``<inertial><mass value=...>`` of a URDF file."""
    p = Path(urdf_path)
    if not p.is_file():
        raise ObjectError(f"YCB urdf {p}: does not exist")
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        raise ObjectError(f"YCB urdf {p}: not valid XML ({exc})") from None
    el = root.find(".//inertial/mass")
    if el is None or el.get("value") is None:
        raise ObjectError(f"YCB urdf {p}: no <inertial><mass value=...> element")
    try:
        m = float(el.get("value"))
    except ValueError:
        raise ObjectError(f"YCB urdf {p}: mass value {el.get('value')!r} is not a number") from None
    if not math.isfinite(m) or m <= 0:
        raise ObjectError(f"YCB urdf {p}: mass must be finite and > 0, got {m}")
    return m


def load_ycb(
    folder: Path | str,
    *,
    mass: float | None = None,
    pose: np.ndarray | None = None,
    name: str | None = None,
    with_visual: bool = True,
) -> GraspObject:
    """A YCB object: collision parts from ``collision_vhacd.obj``, visual from
    ``textured_simple_reoriented.obj`` when present (and ``with_visual``), mass from
    ``model.urdf`` unless ``mass`` (kg) is given. ``name`` defaults to the folder name."""
    d = Path(folder)
    if not d.is_dir():
        raise ObjectError(f"YCB folder {d}: does not exist or is not a folder")
    collision = d / COLLISION_FILE
    if not collision.is_file():
        raise ObjectError(f"YCB folder {d}: missing {COLLISION_FILE}")
    m = check_positive(mass, f"YCB folder {d}: mass (kg)") if mass_given(mass) else urdf_mass(d / URDF_FILE)
    parts = read_collision_parts(collision, 1.0)
    visual = None
    if with_visual and (d / VISUAL_FILE).is_file():
        visual = read_visual_mesh(d / VISUAL_FILE, 1.0)
    return GraspObject.from_parts(
        name or d.name, parts, mass=m, visual=visual, pose=pose, kind="ycb", source=f"YCB {collision}"
    )
