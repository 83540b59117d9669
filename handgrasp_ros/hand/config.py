"""Hand description: load and validate ``config/<hand>.yaml``.

Every length is in metres, every angle in radians, masses in kilograms. A finger
is a planar serial chain in its own frame (``base_xyz``/``base_rpy`` in the palm
frame): it starts straight along local +x and flexes about local +y, so that
``seg_end = base + L (cos th, 0, -sin th)`` with cumulative angles (Hwang 2025).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from handgrasp_ros.exceptions import ConfigError
from handgrasp_ros.hand.tendon import RETURN_TENSION_N, TendonModel, cam_tendon, check_reproduces_cam
from handgrasp_ros.spatial import rpy_to_matrix

#: Finger order used everywhere (fingertip PoseArray, joint-state order, tables).
FINGER_NAMES: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")

_LINK_SUFFIXES = {2: ("proximal", "distal"), 3: ("proximal", "middle", "distal")}
_JOINT_SUFFIXES = {2: ("mcp", "ip"), 3: ("mcp", "pip", "dip")}


@dataclass(frozen=True)
class LinkMesh:
    """A mesh file that replaces a link's procedural geometry (visual and collision)."""

    path: Path
    scale: float
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]


@dataclass(frozen=True)
class FingerConfig:
    """One finger: a planar chain of 2 (thumb) or 3 revolute joints coupled by a cam.

    Attributes:
        name: finger name, one of :data:`FINGER_NAMES`.
        base_xyz: MCP joint position in the palm frame, m.
        base_rpy: finger frame orientation in the palm frame, rad (URDF rpy).
        link_lengths: proximal..distal link lengths, m.
        link_radii: collision capsule radius per link, m.
        joint_limits: (lower, upper) per joint, rad.
        fold_to_mcp: MCP angle at full fold s = 1, rad (``theta_mcp = fold_to_mcp s``).
        cam_multipliers: each joint after the MCP turns this times the joint before it.
        cable_excursion: cable pulled for s = 0 -> 1 of this finger, m.
        meshes: optional mesh per link name.
        tendon_given: the hand file's tendon (``fingers.<name>.tendon``), None: derived from the cam.
        return_tension_N: the return cords' tension at the full fold of the free finger, N.
    """

    name: str
    base_xyz: tuple[float, float, float]
    base_rpy: tuple[float, float, float]
    link_lengths: tuple[float, ...]
    link_radii: tuple[float, ...]
    joint_limits: tuple[tuple[float, float], ...]
    fold_to_mcp: float
    cam_multipliers: tuple[float, ...]
    cable_excursion: float
    meshes: Mapping[str, LinkMesh]
    tendon_given: TendonModel | None = None
    return_tension_N: float = RETURN_TENSION_N

    @property
    def tendon(self) -> TendonModel:
        """The finger as printed (:mod:`handgrasp_ros.hand.tendon`): the hand file's tendon, or the
        one whose free closing is this finger's cam."""
        if self.tendon_given is not None:
            return self.tendon_given
        return cam_tendon(self.joint_per_fold, self.cable_excursion, self.return_tension_N)

    @property
    def n_joints(self) -> int:
        return len(self.link_lengths)

    @property
    def link_names(self) -> tuple[str, ...]:
        return tuple(f"{self.name}_{s}" for s in _LINK_SUFFIXES[self.n_joints])

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(f"{self.name}_{s}" for s in _JOINT_SUFFIXES[self.n_joints])

    @property
    def tip_frame(self) -> str:
        return f"{self.name}_tip"

    @property
    def joint_per_fold(self) -> np.ndarray:
        """dtheta/ds, rad per unit fold: the cam's constant gear ratios."""
        ratios = [self.fold_to_mcp]
        for k in self.cam_multipliers:
            ratios.append(ratios[-1] * k)
        return np.asarray(ratios)

    @property
    def mimic_multipliers(self) -> tuple[float, ...]:
        """Each joint's angle as a multiple of the MCP angle (URDF ``<mimic>`` of MCP)."""
        r = self.joint_per_fold
        return tuple(float(x) for x in r / r[0])

    def base_rotation(self) -> np.ndarray:
        """Rotation palm <- finger frame (URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll))."""
        return rpy_to_matrix(self.base_rpy)


@dataclass(frozen=True)
class HandConfig:
    """The whole hand description, validated."""

    name: str
    palm_size: tuple[float, float, float]
    palm_mass: float
    wrist_lever_arm: float
    full_fold_excursion: float
    wrist_angle_range: tuple[float, float]
    material_density: float
    fingers: tuple[FingerConfig, ...]
    source: Path | None = None
    #: how the wearer's one pull reaches the fingers: ``whippletree`` (fixed shares) or
    #: ``independent`` (each finger's tension free: today's lower bound); see grasp.transmission
    transmission: str = "whippletree"
    #: whippletree shares ``((finger, fraction of the pull), ...)``, summing to 1; empty = equal
    transmission_shares: tuple[tuple[str, float], ...] = ()
    #: how a finger closes: ``coupled`` (one fold, the cam's fixed joint ratios: Hwang 2025, the
    #: URDF's mimic joints; it stops whole at its first contact) or ``tendon`` (the finger as
    #: printed: a tendon over every joint and return cords, :mod:`~handgrasp_ros.hand.tendon`; the
    #: links beyond the first that touches keep curling, :mod:`~handgrasp_ros.contacts.wrapping`)
    finger_model: str = "coupled"

    def finger(self, name: str) -> FingerConfig:
        for f in self.fingers:
            if f.name == name:
                return f
        raise ConfigError(f"unknown finger '{name}' (known: {', '.join(self.finger_names)})")

    @property
    def finger_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fingers)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """All joints in the suite's order: thumb, index, middle, ring, pinky; MCP first."""
        return tuple(j for f in self.fingers for j in f.joint_names)


def load_hand_config(path: str | Path | None = None) -> HandConfig:
    """Read and validate a hand description; raise :class:`ConfigError` naming the bad field.

    Without a path, the package's ``config/raptor_hand.yaml``.
    """
    if path is None or str(path) == "":
        from handgrasp_ros.resources import default_hand_config

        path = default_hand_config()
    path = Path(path)
    return parse_hand_config(read_yaml(path, "hand config"), source=path)


def read_yaml(path: Path, what: str) -> Any:
    """The parsed YAML file ``path``; ConfigError naming ``what`` and the file when it cannot be
    read or parsed."""
    try:
        text = path.read_text()
    except OSError as e:
        raise ConfigError(f"cannot read {what} {path}: {e.strerror}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML: {str(e).splitlines()[0]}") from None


def parse_hand_config(data: Any, source: Path | None = None) -> HandConfig:
    """Validate a hand description already parsed from YAML."""
    where = f"{source}: " if source else ""

    def fail(msg: str) -> ConfigError:
        return ConfigError(where + msg)

    def need(d: Mapping[str, Any], key: str, ctx: str) -> Any:
        if not isinstance(d, Mapping) or key not in d:
            raise fail(f"missing field '{ctx}{key}'")
        return d[key]

    def number(v: Any, field: str, *, positive: bool = False, nonneg: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise fail(f"field '{field}' must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise fail(f"field '{field}' must be positive, got {v}")
        if nonneg and v < 0:
            raise fail(f"field '{field}' must be >= 0, got {v}")
        return float(v)

    def vector(v: Any, n: int, field: str, **kw: bool) -> tuple[float, ...]:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise fail(f"field '{field}' must be a list of {n} numbers, got {v!r}")
        return tuple(number(x, f"{field}[{i}]", **kw) for i, x in enumerate(v))

    if not isinstance(data, Mapping):
        raise fail("the hand config must be a mapping with 'palm', 'cable' and 'fingers'")
    name = str(data.get("name", "hand"))
    palm = need(data, "palm", "")
    palm_size = vector(need(palm, "size", "palm."), 3, "palm.size", positive=True)
    palm_mass = number(need(palm, "mass", "palm."), "palm.mass", positive=True)
    cable = need(data, "cable", "")
    lever = number(need(cable, "wrist_lever_arm", "cable."), "cable.wrist_lever_arm", positive=True)
    full = number(need(cable, "full_fold_excursion", "cable."), "cable.full_fold_excursion", positive=True)
    wr = vector(need(cable, "wrist_angle_range", "cable."), 2, "cable.wrist_angle_range")
    if not wr[0] < wr[1]:
        raise fail(f"field 'cable.wrist_angle_range' must be [lower, upper] with lower < upper, got {list(wr)}")
    density = number(data.get("material_density", 1240.0), "material_density", positive=True)

    return_tension = number(data.get("return_tension_N", RETURN_TENSION_N), "return_tension_N", positive=True)
    fingers_raw = need(data, "fingers", "")
    if not isinstance(fingers_raw, Mapping) or not fingers_raw:
        raise fail("field 'fingers' must map finger names to their description")
    for fname in fingers_raw:
        if fname not in FINGER_NAMES:
            raise fail(f"unknown finger name 'fingers.{fname}' (allowed: {', '.join(FINGER_NAMES)})")
    base_dir = source.parent if source else Path.cwd()
    fingers = []
    for fname in FINGER_NAMES:
        if fname not in fingers_raw:
            continue
        f = fingers_raw[fname]
        ctx = f"fingers.{fname}."
        lengths_raw = need(f, "link_lengths", ctx)
        n = len(lengths_raw) if isinstance(lengths_raw, (list, tuple)) else -1
        expected = 2 if fname == "thumb" else 3
        if n != expected:
            raise fail(f"field '{ctx}link_lengths' must list {expected} lengths for the {fname}, got {lengths_raw!r}")
        lengths = vector(lengths_raw, n, ctx + "link_lengths", positive=True)
        radii = vector(need(f, "link_radii", ctx), n, ctx + "link_radii", positive=True)
        limits_raw = need(f, "joint_limits", ctx)
        if not isinstance(limits_raw, (list, tuple)) or len(limits_raw) != n:
            raise fail(f"field '{ctx}joint_limits' must list {n} [lower, upper] pairs, got {limits_raw!r}")
        limits = []
        for k, lim in enumerate(limits_raw):
            lo, hi = vector(lim, 2, f"{ctx}joint_limits[{k}]")
            if not lo < hi:
                raise fail(f"field '{ctx}joint_limits[{k}]' is out of order: lower {lo} must be < upper {hi}")
            limits.append((lo, hi))
        cams = vector(need(f, "cam_multipliers", ctx), n - 1, ctx + "cam_multipliers", positive=True)
        fold_to_mcp = number(need(f, "fold_to_mcp", ctx), ctx + "fold_to_mcp", positive=True)
        excursion = number(f.get("cable_excursion", full), ctx + "cable_excursion", positive=True)
        meshes = {}
        link_names = tuple(f"{fname}_{s}" for s in _LINK_SUFFIXES[n])
        for lname, m in (f.get("meshes") or {}).items():
            mctx = f"{ctx}meshes.{lname}."
            if lname not in link_names:
                raise fail(f"field '{ctx}meshes.{lname}' names no link of the {fname} (links: {', '.join(link_names)})")
            mpath = Path(str(need(m, "path", mctx)))
            if not mpath.is_absolute():
                mpath = (base_dir / mpath).resolve()
            meshes[lname] = LinkMesh(
                path=mpath,
                scale=number(m.get("scale", 1.0), mctx + "scale", positive=True),
                xyz=vector(m.get("xyz", [0, 0, 0]), 3, mctx + "xyz"),
                rpy=vector(m.get("rpy", [0, 0, 0]), 3, mctx + "rpy"),
            )
        fingers.append(
            FingerConfig(
                name=fname,
                base_xyz=vector(need(f, "base_xyz", ctx), 3, ctx + "base_xyz"),
                base_rpy=vector(need(f, "base_rpy", ctx), 3, ctx + "base_rpy"),
                link_lengths=lengths,
                link_radii=radii,
                joint_limits=tuple(limits),
                fold_to_mcp=fold_to_mcp,
                cam_multipliers=cams,
                cable_excursion=excursion,
                meshes=meshes,
                return_tension_N=return_tension,
            )
        )
        if "tendon" in f:
            tendon = _tendon(f["tendon"], fingers[-1], ctx + "tendon", fail, vector)
            fingers[-1] = dataclasses.replace(fingers[-1], tendon_given=tendon)
        # The cam must keep every joint inside its limits over s in [0, 1].
        for k, (ratio, (lo, hi)) in enumerate(zip(fingers[-1].joint_per_fold, limits)):
            if not (lo <= 0.0 + 1e-12 and ratio <= hi + 1e-12):
                raise fail(
                    f"field '{ctx}joint_limits[{k}]' = [{lo}, {hi}] does not contain the cam range "
                    f"[0, {ratio:.6g}] rad of s in [0, 1]"
                )
    transmission, shares = _transmission(data.get("transmission", {}), [f.name for f in fingers], fail, number)
    finger_model = data.get("finger_model", "coupled")
    if finger_model not in FINGER_MODELS:
        raise fail(f"field 'finger_model' must be one of {', '.join(FINGER_MODELS)}, got {finger_model!r}")
    return HandConfig(
        name=name,
        palm_size=palm_size,
        palm_mass=palm_mass,
        wrist_lever_arm=lever,
        full_fold_excursion=full,
        wrist_angle_range=wr,
        material_density=density,
        fingers=tuple(fingers),
        source=source,
        transmission=transmission,
        transmission_shares=shares,
        finger_model=finger_model,
    )


def _tendon(raw: Any, finger: FingerConfig, ctx: str, fail, vector) -> TendonModel:
    """``fingers.<name>.tendon: {moment_arms: [m per joint], stiffness: [N m/rad per joint]}``; one
    of the two alone takes the other from the cam (``r_j / k_j = (dtheta_j/ds) / T_full``). The
    free closing must reproduce the cam (:func:`~handgrasp_ros.hand.tendon.check_reproduces_cam`)."""
    if not isinstance(raw, Mapping) or not raw:
        raise fail(f"field '{ctx}' must be a mapping with moment_arms and/or stiffness, got {raw!r}")
    for key in raw:
        if key not in ("moment_arms", "stiffness"):
            raise fail(f"unknown field '{ctx}.{key}' (allowed: moment_arms, stiffness)")
    n, a, T = finger.n_joints, finger.joint_per_fold, finger.return_tension_N
    r = vector(raw["moment_arms"], n, ctx + ".moment_arms", positive=True) if "moment_arms" in raw else None
    k = vector(raw["stiffness"], n, ctx + ".stiffness", positive=True) if "stiffness" in raw else None
    if r is None:
        r = tuple(float(v) for v in np.asarray(k) * a / T)
    if k is None:
        k = tuple(float(v) for v in np.asarray(r) * T / a)
    tendon = TendonModel(tuple(r), tuple(k))
    try:
        check_reproduces_cam(tendon, a, finger.cable_excursion, ctx + (".stiffness" if "stiffness" in raw else ".moment_arms"))
    except ConfigError as e:
        raise fail(str(e)) from None
    return tendon


#: how a hand config's fingers may close (``HandConfig.finger_model``)
FINGER_MODELS: tuple[str, ...] = ("coupled", "tendon")
#: the transmissions a hand config may name
TRANSMISSIONS: tuple[str, ...] = ("whippletree", "independent")


def _transmission(raw: Any, fingers: list[str], fail, number) -> tuple[str, tuple[tuple[str, float], ...]]:
    """``transmission: {kind: whippletree|independent, shares: {finger: fraction}}``, validated."""
    if not isinstance(raw, Mapping):
        raise fail(f"field 'transmission' must be a mapping with 'kind' (and 'shares'), got {raw!r}")
    for key in raw:
        if key not in ("kind", "shares"):
            raise fail(f"unknown field 'transmission.{key}' (allowed: kind, shares)")
    kind = raw.get("kind", "whippletree")
    if kind not in TRANSMISSIONS:
        raise fail(f"field 'transmission.kind' must be one of {', '.join(TRANSMISSIONS)}, got {kind!r}")
    shares_raw = raw.get("shares") or {}
    if not isinstance(shares_raw, Mapping):
        raise fail(f"field 'transmission.shares' must map finger names to fractions, got {shares_raw!r}")
    shares = {}
    for fname, v in shares_raw.items():
        if fname not in fingers:
            raise fail(f"field 'transmission.shares.{fname}' names no finger of the hand ({', '.join(fingers)})")
        shares[fname] = number(v, f"transmission.shares.{fname}", nonneg=True)
    if shares:
        if set(shares) != set(fingers):
            missing = [f for f in fingers if f not in shares]
            raise fail(f"field 'transmission.shares' must give every finger a share; missing {', '.join(missing)}")
        if abs(sum(shares.values()) - 1.0) > 1e-9:
            raise fail(f"field 'transmission.shares' must sum to 1, got {sum(shares.values()):.9g}")
    return str(kind), tuple((f, shares[f]) for f in fingers if f in shares)
