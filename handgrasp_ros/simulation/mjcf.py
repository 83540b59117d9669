"""The MuJoCo model of the suite's hand holding an object, written from the suite's own data.

Everything comes from what the quasi-static analysis uses, so that the two judge the same
mechanism:

* **the hand**: the URDF the suite generates (``HandKinematics.urdf``): every link's inertial
  (mass, centre of mass, inertia) and collision elements (the finger capsules, the palm box), every
  joint's origin, axis and limits. The palm is fixed: the world frame is the palm frame
  (REP 103: x toward the fingertips, y toward the thumb, z out of the back of the hand).
* **the coupling**: a finger is one degree of freedom, the fold ``s``; each further joint follows
  its MCP as ``theta_j = (r_j / r_0) theta_mcp`` (the URDF's ``<mimic>`` ratios, Hwang 2025's cam),
  a MuJoCo joint equality constraint.
* **the cable**: one fixed tendon per finger, ``x = sum_j c_j theta_j`` with
  ``c_j = (dx/ds) r_j / |r|^2`` (``r = dtheta/ds``), so that along the cam ``dx = (dx/ds) ds``:
  a tension ``T`` on it does the virtual work ``T dx`` of the suite's cable statics
  (``tau_s = T dx/ds``), and a motor actuator on it applies the tension (N).
* **the finger as printed** (hand config ``finger_model: tendon``): no coupling; the fixed tendon
  is the finger's own, ``x = sum_j r_j theta_j`` (its moment arms, :mod:`~handgrasp_ros.hand.tendon`),
  so ``T`` turns joint ``j`` with ``r_j T``, and each joint carries its return cord as a joint
  spring (``stiffness`` ``k_j`` about ``theta_j = 0``): a free finger settles at
  ``theta_j = r_j T / k_j``, the cam.
* **the object**: a free body at its pose with its mass, centre of mass and inertia; spheres,
  capsules, cylinders and boxes are MuJoCo's exact primitives, polyhedra and mesh parts are
  MuJoCo meshes (MuJoCo collides a mesh as its convex hull, so each part must be convex: a
  decomposition such as the YCB ``collision_vhacd.obj`` is; a watertight part whose hull is more
  than :data:`NONCONVEX_HULL_EXCESS` larger is decomposed into convex parts by CoACD (Wei et al.
  2022, approximate convex decomposition), the others are simulated as their hulls; both are
  reported in ``SimModel.notes``).
* **contacts**: hand against object only (hand links do not collide with each other), Coulomb
  friction ``mu`` on MuJoCo's elliptic cones, ``condim`` 3 (hard finger) or 4 (soft finger:
  torsional friction).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np
import trimesh

from handgrasp_ros.exceptions import SimulationError
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.body import GraspObject, mesh_digest
from handgrasp_ros.spatial import quat_from_matrix, quat_from_rpy, quat_to_matrix

#: standard gravity, m/s^2
G0: float = 9.81
#: hand geoms collide with the object only (contype / conaffinity bits)
_HAND_BITS = ("1", "2")
_OBJECT_BITS = ("2", "1")


@dataclass(frozen=True)
class SimOptions:
    """Simulation settings (SI units).

    Attributes:
        timestep: integration step, s.
        mu: Coulomb friction coefficient hand-object (MuJoCo combines the two geoms' friction by
            their maximum; both get ``mu``).
        condim: 3 (hard finger: normal + 2 tangential) or 4 (soft finger: + torsion).
        torsional_friction: torsional friction coefficient for ``condim`` 4, m.
        impratio: MuJoCo's ratio of frictional to normal constraint impedance; > 1 makes static
            friction stiffer (less creep under a steady load), as grasping models commonly use.
        contact_timeconst: the contact's soft-constraint time constant, s (MuJoCo ``solref``).
        coupling_timeconst: time constant of the cam coupling's joint equalities, s: a printed
            cam and its strings are stiff (MuJoCo's default 0.02 s lets a hard squeeze bend the
            distal joints away from the cam ratios, and moves the pull at which an object is
            squeezed out of the hand from 40-60 N to 30-40 N on poly seed 9003).
        joint_damping: viscous damping of every finger joint, N m s / rad.
        joint_armature: rotor inertia added to every finger joint, kg m^2 (numerical stability of
            the light links).
        gravity_direction: unit gravity direction in the palm frame; magnitude :data:`G0`.
    """

    timestep: float = 5e-4
    mu: float = 0.5
    condim: int = 3
    torsional_friction: float = 0.005
    impratio: float = 10.0
    contact_timeconst: float = 0.004
    coupling_timeconst: float = 0.002
    joint_damping: float = 2e-3
    joint_armature: float = 2e-5
    gravity_direction: tuple[float, float, float] = (0.0, -1.0, 0.0)


@dataclass
class SimModel:
    """A compiled model and the names that the protocol addresses.

    Attributes:
        model: the ``mujoco.MjModel``.
        fingers: finger names, one actuator each (actuator ``k`` pulls ``fingers[k]``'s cable).
        object_body: id of the object's body; ``weld``: id of the equality that holds the object
            at its pose until release.
        hand_geoms: geom id -> link name; ``object_geoms``: the object's geom ids.
        notes: what the model approximates (e.g. a non-convex part simulated as its hull).
    """

    model: object
    fingers: tuple[str, ...]
    object_body: int
    weld: int
    hand_geoms: dict[int, str]
    object_geoms: frozenset[int]
    notes: list[str] = field(default_factory=list)


def _s(xs) -> str:
    return " ".join(repr(float(x)) for x in xs)


def _urdf_inertials(urdf: str) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """link -> (mass kg, com (3,) m in the link frame, inertia (3, 3) kg m^2 about the com, link axes)."""
    out = {}
    for link in ET.fromstring(urdf).findall("link"):
        el = link.find("inertial")
        if el is None:
            continue
        origin = el.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        mass = float(el.find("mass").get("value"))
        i = el.find("inertia")
        ixx, iyy, izz, ixy, ixz, iyz = (float(i.get(k, "0")) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        R = quat_to_matrix(quat_from_rpy(rpy))
        out[link.get("name")] = (mass, np.array(xyz), R @ inertia @ R.T)
    return out



def _inertial(parent: ET.Element, mass: float, com: np.ndarray, inertia: np.ndarray) -> None:
    full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
    ET.SubElement(parent, "inertial", pos=_s(com), mass=repr(float(mass)), fullinertia=_s(full))


def _link_geoms(body: ET.Element, kin: HandKinematics, link: str) -> None:
    for k, el in enumerate(kin.tree.collisions.get(link, [])):
        name = f"{link}_{k}"
        common = {"name": name, "contype": _HAND_BITS[0], "conaffinity": _HAND_BITS[1], "group": "1"}
        if el.kind == "capsule":
            e0, e1 = el.axis_ends()
            ET.SubElement(body, "geom", type="capsule", fromto=_s(list(e0) + list(e1)), size=repr(el.radius), **common)
        elif el.kind == "sphere":
            ET.SubElement(body, "geom", type="sphere", pos=_s(el.p), size=repr(el.radius), **common)
        elif el.kind == "cylinder":
            ET.SubElement(body, "geom", type="cylinder", pos=_s(el.p), quat=_s(el.q),
                          size=_s([el.radius, el.half_length]), **common)
        elif el.kind == "box":
            ET.SubElement(body, "geom", type="box", pos=_s(el.p), quat=_s(el.q),
                          size=_s([s / 2 for s in el.size]), **common)
        else:
            raise SimulationError(f"link {link!r}: a {el.kind} collision element cannot be simulated yet "
                                  "(capsule, sphere, cylinder and box links can)")


def _object_inertia(obj: GraspObject) -> np.ndarray:
    """(3, 3) inertia of ``obj`` about its centre of mass in the object frame, kg m^2, for its mass:
    the collision parts at uniform density (each part's hull where it is not closed)."""
    parts = [p if p.is_watertight else p.convex_hull for p in obj.collision_parts]
    volume = sum(abs(float(p.volume)) for p in parts)
    inertia = np.zeros((3, 3))
    for p in parts:
        mp = trimesh.Trimesh(p.vertices, p.faces, process=False)
        if mp.volume < 0:
            mp.invert()
        d = mp.center_mass - obj.centroid
        I_c = np.asarray(mp.moment_inertia)  # density 1, about the part's own centre of mass
        inertia += I_c + mp.volume * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return inertia * (obj.mass / volume)


#: A part whose convex hull exceeds its volume by more than this fraction is decomposed.
NONCONVEX_HULL_EXCESS: float = 0.10
#: CoACD's concavity threshold (its default): the largest distance, over the part's size, between
#: a convex piece and the surface it stands for.
COACD_THRESHOLD: float = 0.05
_CONVEX_PARTS: dict[str, list[np.ndarray]] = {}


def convex_parts(part: trimesh.Trimesh) -> list[np.ndarray]:
    """The vertices of each convex piece MuJoCo simulates ``part`` as: its hull when it is
    convex enough (or not watertight: no volume to compare), else its CoACD pieces (kept per
    process by the mesh's digest: a decomposition takes about a second)."""
    hull = part.convex_hull
    if not part.is_watertight or float(hull.volume) <= (1.0 + NONCONVEX_HULL_EXCESS) * abs(float(part.volume)):
        return [np.asarray(hull.vertices, dtype=float)]
    key = mesh_digest(part.vertices, part.faces)
    if key not in _CONVEX_PARTS:
        import coacd

        coacd.set_log_level("error")
        pieces = coacd.run_coacd(coacd.Mesh(np.asarray(part.vertices), np.asarray(part.faces)), threshold=COACD_THRESHOLD)
        _CONVEX_PARTS[key] = [np.asarray(v, dtype=float) for v, _ in pieces]
    return _CONVEX_PARTS[key]


def _object_body(world: ET.Element, asset: ET.Element, obj: GraspObject, opts: SimOptions) -> list[str]:
    notes: list[str] = []
    pose = obj.pose
    body = ET.SubElement(world, "body", name="object", pos=_s(pose[:3, 3]), quat=_s(quat_from_matrix(pose[:3, :3])))
    ET.SubElement(body, "freejoint", name="object_free")
    _inertial(body, obj.mass, obj.centroid, _object_inertia(obj))
    common = {"contype": _OBJECT_BITS[0], "conaffinity": _OBJECT_BITS[1], "group": "2"}
    p = obj.params
    if obj.kind == "sphere" and len(obj.collision_parts) == 1:
        ET.SubElement(body, "geom", name="object_0", type="sphere", size=repr(float(p["radius"])), **common)
    elif obj.kind in ("capsule", "cylinder") and len(obj.collision_parts) == 1:
        ET.SubElement(body, "geom", name="object_0", type=obj.kind,
                      size=_s([float(p["radius"]), float(p["length"]) / 2]), **common)
    elif obj.kind == "box" and len(obj.collision_parts) == 1 and "size" in p:
        ET.SubElement(body, "geom", name="object_0", type="box", size=_s([s / 2 for s in p["size"]]), **common)
    else:
        for k, part in enumerate(obj.collision_parts):
            pieces = convex_parts(part)
            excess = float(part.convex_hull.volume) / abs(float(part.volume)) if part.is_watertight else 1.0
            if len(pieces) > 1:
                notes.append(f"object part {k} is not convex ({excess:.2f}x its volume in its hull): "
                             f"simulated as {len(pieces)} convex pieces (CoACD)")
            elif excess > 1.0 + 1e-2:
                notes.append(f"object part {k} is simulated as its convex hull ({excess:.2f}x its volume)")
            for j, vertices in enumerate(pieces):
                name = f"object_{k}" if len(pieces) == 1 else f"object_{k}_{j}"
                ET.SubElement(asset, "mesh", name=f"{name}_mesh", vertex=_s(vertices.ravel()))
                ET.SubElement(body, "geom", name=name, type="mesh", mesh=f"{name}_mesh", **common)
    return notes


def build_model(kin: HandKinematics, obj: GraspObject, opts: SimOptions = SimOptions()) -> SimModel:
    """The compiled MuJoCo model of ``kin``'s hand with ``obj`` at its pose (see the module doc).

    Raises :class:`SimulationError` for what cannot be simulated (a mesh link, a bad option).
    """
    import mujoco

    if opts.condim not in (1, 3, 4, 6):
        raise SimulationError(f"condim must be 1, 3, 4 or 6, got {opts.condim}")
    if not (opts.timestep > 0 and math.isfinite(opts.timestep)):
        raise SimulationError(f"timestep must be finite and > 0 s, got {opts.timestep}")
    g = np.asarray(opts.gravity_direction, dtype=float)
    if g.shape != (3,) or not np.isfinite(g).all() or np.linalg.norm(g) == 0:
        raise SimulationError(f"gravity_direction must be 3 finite numbers, not all 0, got {opts.gravity_direction}")
    g = G0 * g / np.linalg.norm(g)

    root = ET.Element("mujoco", model=f"{kin.config.name}_grasp")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(root, "option", timestep=repr(opts.timestep), gravity=_s(g), cone="elliptic",
                  impratio=repr(opts.impratio), integrator="implicitfast")
    default = ET.SubElement(root, "default")
    # every geom, hand and object, carries mu: MuJoCo takes the larger of a pair's frictions, and
    # its default of 1 on the hand would make every grasp twice as grippy as the suite judges it
    ET.SubElement(default, "geom", solref=_s([opts.contact_timeconst, 1.0]), solimp="0.95 0.99 0.0005",
                  condim=str(opts.condim), friction=_s([opts.mu, opts.torsional_friction, 1e-4]))
    ET.SubElement(default, "joint", damping=repr(opts.joint_damping), armature=repr(opts.joint_armature))
    asset = ET.SubElement(root, "asset")
    world = ET.SubElement(root, "worldbody")

    inertials = _urdf_inertials(kin.urdf)
    tree = kin.tree
    tendon_fingers = kin.config.finger_model == "tendon"
    palm = ET.SubElement(world, "body", name=tree.root)
    _link_geoms(palm, kin, tree.root)
    bodies = {tree.root: palm}
    for finger in kin.config.fingers:
        for k, (link, (lo, hi)) in enumerate(zip(finger.link_names, finger.joint_limits)):
            j = tree.joints[link]
            body = ET.SubElement(bodies[j.parent], "body", name=link, pos=_s(j.p), quat=_s(j.q))
            mass, com, inertia = inertials[link]
            _inertial(body, mass, com, inertia)
            spring = {"stiffness": repr(float(finger.tendon.k[k])), "springref": "0"} if tendon_fingers else {}
            ET.SubElement(body, "joint", name=j.name, type="hinge", axis=_s(j.axis), range=_s([lo, hi]), **spring)
            _link_geoms(body, kin, link)
            bodies[link] = body
    notes = _object_body(world, asset, obj, opts)

    equality = ET.SubElement(root, "equality")
    # the hand that presents the object holds it stiffly (its own solver impedance, not the contacts')
    ET.SubElement(equality, "weld", name="hold_object", body1="object", solref=_s([2 * opts.timestep, 1.0]),
                  solimp="0.99 0.999 0.0001")
    tendon = ET.SubElement(root, "tendon")
    actuator = ET.SubElement(root, "actuator")
    for finger in kin.config.fingers:
        r = np.asarray(finger.joint_per_fold, dtype=float)
        if tendon_fingers:
            c = finger.tendon.r
        else:
            for name, rj in zip(finger.joint_names[1:], r[1:]):
                ET.SubElement(equality, "joint", joint1=name, joint2=finger.joint_names[0],
                              polycoef=_s([0.0, rj / r[0], 0.0, 0.0, 0.0]), solref=_s([opts.coupling_timeconst, 1.0]))
            c = finger.cable_excursion * r / float(r @ r)
        fixed = ET.SubElement(tendon, "fixed", name=f"{finger.name}_cable")
        for name, cj in zip(finger.joint_names, c):
            ET.SubElement(fixed, "joint", joint=name, coef=repr(float(cj)))
        ET.SubElement(actuator, "motor", name=f"{finger.name}_pull", tendon=f"{finger.name}_cable", gear="1")

    xml = ET.tostring(root, encoding="unicode")
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as e:
        raise SimulationError(f"MuJoCo rejected the model: {e}") from None
    hand_geoms, object_geoms = {}, set()
    for gid in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, gid) or ""
        if name.startswith("object_"):
            object_geoms.add(gid)
        else:
            hand_geoms[gid] = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[gid]))
    return SimModel(model=model, fingers=kin.config.finger_names,
                    object_body=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "object"),
                    weld=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, "hold_object"),
                    hand_geoms=hand_geoms, object_geoms=frozenset(object_geoms), notes=notes)
