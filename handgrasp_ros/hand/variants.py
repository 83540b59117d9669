"""Hand variants: a base hand description plus named design changes (``config/variants.yaml``).

e-NABLE hands are printed at different scales, with different fingertip materials and cable
set-ups. A variants file names each such design as a set of changes to one base hand::

    base: raptor_hand.yaml          # relative to the variants file
    variants:
      raptor_1.2_rubber:
        scale: 1.2                  # every length of the hand x 1.2 (palm, finger bases, links, radii,
                                    # the cable's lever arm and excursion); the palm mass x 1.2^3
        mu: 0.8                     # friction of the fingertips on the object (a grasp setting)
        full_fold_excursion: 0.024  # m of cable for s = 0 -> 1 (after scale; each finger's own
                                    # cable_excursion follows in proportion)
        link_lengths: {index: [0.04, 0.03, 0.03]}   # m, after scale (replaces the scaled ones)
        cam_multipliers: {index: [0.8, 0.7]}
        finger_model: tendon        # coupled (the cam) | tendon (the finger as printed: it wraps)

Changes are applied to the base YAML data, then the result is validated by
:func:`~handgrasp_ros.hand.config.parse_hand_config` exactly as ``raptor_hand.yaml`` is, so a
variant that breaks the hand (a cam range outside a joint limit, say) is refused with that
field named. A bad variant field raises one :class:`~handgrasp_ros.exceptions.ConfigError`
naming it (``variants.<name>.<field>``).

The cable excursion per unit fold ``dx/ds`` (``full_fold_excursion``) trades wrist range
against pull: the cable tension of finger ``i`` is ``T_i = tau_s,i / (dx/ds)_i`` (the fold
torque over the excursion rate, ``grasp.cable_tension``), while the wrist angle that commands
fold ``s`` is ``s (dx/ds) / wrist_lever_arm`` (:meth:`CableModel.wrist_angle_for_fold`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from handgrasp_ros.exceptions import ConfigError
from handgrasp_ros.hand.config import FINGER_NAMES, HandConfig, parse_hand_config, read_yaml

#: Fields a variant may set.
VARIANT_FIELDS: tuple[str, ...] = ("scale", "mu", "full_fold_excursion", "link_lengths", "cam_multipliers",
                                   "finger_model", "description")


@dataclass(frozen=True)
class HandVariant:
    """One design of the study.

    Attributes:
        name: the variant's name (a key of ``variants``).
        scale: overall scale of the hand's lengths relative to the base hand, dimensionless.
        mu: Coulomb friction of the fingertips on the object (None: the study's setting).
        full_fold_excursion_m: cable excursion of a full fold s = 0 -> 1 after the changes, m.
        wrist_lever_arm_m: cable excursion per radian of wrist flexion after the changes, m/rad.
        config: the variant's validated hand description.
        changes: the variant's raw fields as written (for the dataset card).
        description: free text.
    """

    name: str
    scale: float
    mu: float | None
    full_fold_excursion_m: float
    wrist_lever_arm_m: float
    config: HandConfig
    changes: Mapping[str, Any]
    description: str = ""

    def urdf(self) -> str:
        """The variant's URDF text, generated on demand (:func:`handgrasp_ros.hand.urdf.generate_urdf`)."""
        from handgrasp_ros.hand.urdf import generate_urdf

        return generate_urdf(self.config)

def _scale_hand_data(data: dict[str, Any], k: float) -> None:
    """Scale every length of a raw hand description by ``k`` in place (mass of the palm by k^3).

    Angles, cam ratios and the material density do not change: a hand printed at scale k.
    """
    palm = data.get("palm") or {}
    if isinstance(palm, dict):
        if isinstance(palm.get("size"), list):
            palm["size"] = [_sc(v, k) for v in palm["size"]]
        if _is_num(palm.get("mass")):
            palm["mass"] = palm["mass"] * k**3
    cable = data.get("cable") or {}
    if isinstance(cable, dict):
        for key in ("wrist_lever_arm", "full_fold_excursion"):
            if _is_num(cable.get(key)):
                cable[key] = cable[key] * k
    for f in (data.get("fingers") or {}).values():
        if not isinstance(f, dict):
            continue
        for key in ("base_xyz", "link_lengths", "link_radii"):
            if isinstance(f.get(key), list):
                f[key] = [_sc(v, k) for v in f[key]]
        if _is_num(f.get("cable_excursion")):
            f["cable_excursion"] = f["cable_excursion"] * k
        for m in (f.get("meshes") or {}).values():
            if isinstance(m, dict):
                m["scale"] = _sc(m.get("scale", 1.0), k)
                if isinstance(m.get("xyz"), list):
                    m["xyz"] = [_sc(v, k) for v in m["xyz"]]


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _sc(v: Any, k: float) -> Any:
    """``v k`` for a number; anything else passes through for parse_hand_config to name."""
    return v * k if _is_num(v) else v


def make_variant(name: str, changes: Mapping[str, Any], base_data: Mapping[str, Any],
                 base_source: Path | None = None, where: str = "") -> HandVariant:
    """Apply ``changes`` (a variant's fields) to the raw base hand description and validate.

    Raises :class:`ConfigError` naming the first bad field (``variants.<name>.<field>``).
    """
    ctx = f"variants.{name}"

    def fail(msg: str) -> ConfigError:
        return ConfigError(f"{where}{msg}")

    if not isinstance(changes, Mapping):
        raise fail(f"field '{ctx}' must be a mapping of changes ({', '.join(VARIANT_FIELDS)}), got {changes!r}")
    for key in changes:
        if key not in VARIANT_FIELDS:
            raise fail(f"unknown field '{ctx}.{key}' (allowed: {', '.join(VARIANT_FIELDS)})")

    def number(key: str, *, positive: bool) -> float | None:
        if key not in changes:
            return None
        v = changes[key]
        if not _is_num(v) or not math.isfinite(v):
            raise fail(f"field '{ctx}.{key}' must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise fail(f"field '{ctx}.{key}' must be positive, got {v}")
        if not positive and v < 0:
            raise fail(f"field '{ctx}.{key}' must be >= 0, got {v}")
        return float(v)

    scale = number("scale", positive=True)
    mu = number("mu", positive=False)
    excursion = number("full_fold_excursion", positive=True)
    data = copy.deepcopy(dict(base_data))
    if scale is not None and scale != 1.0:
        _scale_hand_data(data, scale)
    fingers = data.get("fingers") if isinstance(data.get("fingers"), dict) else {}
    if excursion is not None:
        cable = data.get("cable")
        old = cable.get("full_fold_excursion") if isinstance(cable, dict) else None
        if not _is_num(old) or old <= 0:
            raise fail(f"field '{ctx}.full_fold_excursion': the base hand has no valid cable.full_fold_excursion")
        cable["full_fold_excursion"] = excursion
        for f in fingers.values():  # a finger's own excursion keeps its proportion to the full fold's
            if isinstance(f, dict) and _is_num(f.get("cable_excursion")):
                f["cable_excursion"] = f["cable_excursion"] * excursion / old
    for key in ("link_lengths", "cam_multipliers"):
        per_finger = changes.get(key)
        if per_finger is None:
            continue
        if not isinstance(per_finger, Mapping):
            raise fail(f"field '{ctx}.{key}' must map finger names to lists, got {per_finger!r}")
        for fname, values in per_finger.items():
            if fname not in FINGER_NAMES or fname not in fingers:
                raise fail(f"field '{ctx}.{key}.{fname}' names no finger of the base hand "
                           f"(fingers: {', '.join(str(f) for f in fingers)})")
            if not isinstance(values, list) or not all(_is_num(v) for v in values):
                raise fail(f"field '{ctx}.{key}.{fname}' must be a list of numbers, got {values!r}")
            fingers[fname][key] = [float(v) for v in values]
    if "finger_model" in changes:
        data["finger_model"] = changes["finger_model"]  # checked with the hand below
    base_name = str(data.get("name", "hand"))
    data["name"] = f"{base_name}_{name}"
    try:
        config = parse_hand_config(data, source=base_source)
    except ConfigError as e:  # name the variant the bad value came from
        raise fail(f"variant '{name}' gives an invalid hand: {e}") from None
    desc = changes.get("description", "")
    return HandVariant(name=name, scale=1.0 if scale is None else scale, mu=mu,
                       full_fold_excursion_m=config.full_fold_excursion, wrist_lever_arm_m=config.wrist_lever_arm,
                       config=config, changes=dict(changes), description=str(desc))


def parse_variants(data: Any, source: Path | None = None) -> list[HandVariant]:
    """Validate a variants description already parsed from YAML (see the module docstring)."""
    where = f"{source}: " if source else ""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}the variants file must be a mapping with 'base' and 'variants'")
    for key in data:
        if key not in ("base", "variants"):
            raise ConfigError(f"{where}unknown field '{key}' (allowed: base, variants)")
    base = data.get("base")
    if base is None:
        from handgrasp_ros.resources import default_hand_config

        base_path = default_hand_config()
    elif isinstance(base, str) and base.strip():
        base_path = Path(base)
        if not base_path.is_absolute():
            base_path = ((source.parent if source else Path.cwd()) / base_path).resolve()
    else:
        raise ConfigError(f"{where}field 'base' must be the path of a hand config, got {base!r}")
    try:
        base_data = read_yaml(base_path, "hand config")
    except ConfigError as e:
        raise ConfigError(f"{where}field 'base': {e}") from None
    if not isinstance(base_data, Mapping):
        raise ConfigError(f"{where}field 'base': {base_path} is not a hand description")
    parse_hand_config(base_data, source=base_path)  # the base itself is valid
    raw = data.get("variants")
    if not isinstance(raw, Mapping) or not raw:
        raise ConfigError(f"{where}field 'variants' must map variant names to their changes")
    out = []
    for name, changes in raw.items():
        if not isinstance(name, str) or not name or not all(ch.isalnum() or ch in "._-" for ch in name):
            raise ConfigError(f"{where}variant name {name!r} must be non-empty letters, digits, '.', '_' or '-'")
        out.append(make_variant(name, changes if changes is not None else {}, base_data, base_path, where))
    return out


def load_variants(path: str | Path | None = None) -> list[HandVariant]:
    """Read and validate a variants file; raise :class:`ConfigError` naming the bad field.

    Without a path, the package's ``config/variants.yaml``.
    """
    if path is None or str(path) == "":
        from handgrasp_ros.resources import share_dir

        path = share_dir() / "config" / "variants.yaml"
    path = Path(path)
    return parse_variants(read_yaml(path, "variants file"), source=path)


__all__ = ["HandVariant", "VARIANT_FIELDS", "load_variants", "make_variant", "parse_variants"]
