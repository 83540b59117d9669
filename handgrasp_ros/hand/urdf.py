"""Generate the hand's URDF from its description.

The output is reproducible: the same config gives the same bytes. Coupled joints
are ``<mimic>`` joints of the finger's MCP joint (never a mimic of a mimic, which
is not portable: the DIP mimics the MCP with the product multiplier); with
``finger_model: tendon`` every joint is an independent revolute joint (a finger that wraps
an object leaves the cam, and a mimic would let robot_state_publisher overwrite its angles). Each link is
a capsule (a cylinder plus two end spheres, all standard URDF) along its local +x,
unless the config gives it a mesh.

CLI: ``python -m handgrasp_ros.hand.urdf config/raptor_hand.yaml -o urdf/raptor_hand.urdf``
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.config import FingerConfig, HandConfig, LinkMesh, load_hand_config

#: Effort and velocity limits written into every revolute joint (URDF requires them).
JOINT_EFFORT_NM = 2.0
JOINT_VELOCITY_RAD_S = 10.0


def _f(x: float) -> str:
    """Shortest round-trip decimal of a float: reproducible and exact."""
    x = float(x)
    if x == 0.0:
        return "0"
    return repr(x)


def _v(xs: Sequence[float]) -> str:
    return " ".join(_f(x) for x in xs)


def capsule_inertial(length: float, radius: float, density: float) -> tuple[float, tuple[float, float, float]]:
    """Mass (kg) and principal inertia (kg m^2, about the COM, axis along x) of a solid capsule.

    The hemispherical caps are counted in the mass and approximated as part of a
    cylinder of the same total length for the inertia: good to a few percent, which
    is all a quasi-static grasp analysis needs from link inertials.
    """
    m = density * (math.pi * radius**2 * length + 4.0 / 3.0 * math.pi * radius**3)
    total = length + 2.0 * radius
    i_axis = 0.5 * m * radius**2
    i_perp = m * (3.0 * radius**2 + total**2) / 12.0
    return m, (i_axis, i_perp, i_perp)


def _geometry_capsule(tag: str, name: str, length: float, radius: float) -> list[str]:
    half_pi = math.pi / 2.0
    return [
        f'    <{tag} name="{name}_shaft">',
        f'      <origin xyz="{_v((length / 2.0, 0.0, 0.0))}" rpy="{_v((0.0, half_pi, 0.0))}"/>',
        f'      <geometry><cylinder radius="{_f(radius)}" length="{_f(length)}"/></geometry>',
        f"    </{tag}>",
        f'    <{tag} name="{name}_base_cap">',
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'      <geometry><sphere radius="{_f(radius)}"/></geometry>',
        f"    </{tag}>",
        f'    <{tag} name="{name}_end_cap">',
        f'      <origin xyz="{_v((length, 0.0, 0.0))}" rpy="0 0 0"/>',
        f'      <geometry><sphere radius="{_f(radius)}"/></geometry>',
        f"    </{tag}>",
    ]


def _geometry_mesh(tag: str, name: str, mesh: LinkMesh) -> list[str]:
    s = _f(mesh.scale)
    return [
        f'    <{tag} name="{name}_mesh">',
        f'      <origin xyz="{_v(mesh.xyz)}" rpy="{_v(mesh.rpy)}"/>',
        f'      <geometry><mesh filename="file://{mesh.path}" scale="{s} {s} {s}"/></geometry>',
        f"    </{tag}>",
    ]


def _link(name: str, length: float, radius: float, density: float, mesh: LinkMesh | None) -> list[str]:
    m, (ixx, iyy, izz) = capsule_inertial(length, radius, density)
    out = [
        f'  <link name="{name}">',
        "    <inertial>",
        f'      <origin xyz="{_v((length / 2.0, 0.0, 0.0))}" rpy="0 0 0"/>',
        f'      <mass value="{_f(m)}"/>',
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>',
        "    </inertial>",
    ]
    for tag in ("visual", "collision"):
        if mesh is not None:
            out += _geometry_mesh(tag, name, mesh)
        else:
            out += _geometry_capsule(tag, name, length, radius)
    out.append("  </link>")
    return out


def _finger(finger: FingerConfig, density: float, coupled: bool = True) -> list[str]:
    out: list[str] = [f"  <!-- {finger.name} -->"]
    parent = "palm"
    mimic = finger.mimic_multipliers
    for k, (link, joint) in enumerate(zip(finger.link_names, finger.joint_names)):
        out += _link(link, finger.link_lengths[k], finger.link_radii[k], density, finger.meshes.get(link))
        if k == 0:
            xyz, rpy = finger.base_xyz, finger.base_rpy
        else:
            xyz, rpy = (finger.link_lengths[k - 1], 0.0, 0.0), (0.0, 0.0, 0.0)
        lo, hi = finger.joint_limits[k]
        out += [
            f'  <joint name="{joint}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{link}"/>',
            f'    <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>',
            '    <axis xyz="0 1 0"/>',
            f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{_f(JOINT_EFFORT_NM)}" velocity="{_f(JOINT_VELOCITY_RAD_S)}"/>',
        ]
        if k > 0 and coupled:
            out.append(f'    <mimic joint="{finger.joint_names[0]}" multiplier="{_f(mimic[k])}" offset="0"/>')
        out.append("  </joint>")
        parent = link
    out += [
        f'  <link name="{finger.tip_frame}"/>',
        f'  <joint name="{finger.tip_frame}_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{finger.tip_frame}"/>',
        f'    <origin xyz="{_v((finger.link_lengths[-1], 0.0, 0.0))}" rpy="0 0 0"/>',
        "  </joint>",
    ]
    return out


def generate_urdf(config: HandConfig) -> str:
    """The URDF text of a hand: palm, finger links, revolute joints with mimic couplings, tips."""
    sx, sy, sz = config.palm_size
    m = config.palm_mass
    lines = [
        '<?xml version="1.0"?>',
        "<!-- Generated by handgrasp_ros.hand.urdf from the hand config; do not edit by hand. -->",
        f'<robot name="{config.name}">',
        '  <link name="palm">',
        "    <inertial>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'      <mass value="{_f(m)}"/>',
        f'      <inertia ixx="{_f(m * (sy**2 + sz**2) / 12.0)}" ixy="0" ixz="0" '
        f'iyy="{_f(m * (sx**2 + sz**2) / 12.0)}" iyz="0" izz="{_f(m * (sx**2 + sy**2) / 12.0)}"/>',
        "    </inertial>",
    ]
    for tag in ("visual", "collision"):
        lines += [
            f'    <{tag} name="palm_box">',
            '      <origin xyz="0 0 0" rpy="0 0 0"/>',
            f'      <geometry><box size="{_v(config.palm_size)}"/></geometry>',
            f"    </{tag}>",
        ]
    lines.append("  </link>")
    for finger in config.fingers:
        lines += _finger(finger, config.material_density, config.finger_model == "coupled")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="handgrasp urdf", description="Generate the hand URDF from its YAML description.")
    parser.add_argument("config", type=Path, help="hand description, e.g. config/raptor_hand.yaml")
    parser.add_argument("-o", "--output", type=Path, help="URDF file to write (default: stdout)")
    args = parser.parse_args(argv)
    try:
        text = generate_urdf(load_hand_config(args.config))
        if args.output:
            args.output.parent.mkdir(parents=True, exist_ok=True)
            args.output.write_text(text)
        else:
            sys.stdout.write(text)
    except (HandgraspError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
