"""The settings of a grasp analysis: every default, range and check in one place.

:class:`GraspSettings` is what every tool judges a grasp with: ``handgrasp evaluate``,
``batch``, ``plan`` and ``study`` build it from their command line (:func:`add_arguments`,
:func:`from_args`), grasp_node and grasp_planner_node from their ROS parameters
(:func:`from_parameters`, whose descriptors :mod:`handgrasp_ros.nodes.parameters` makes
from :data:`SPECS`). Each field carries its :class:`Spec`: the description with its unit,
the range or the choices, the command-line option and the ROS parameter name. Adding a
setting is one field here plus its use: the options, the parameters, their ranges, the
check and the YAML test follow.

Gravity defaults to (0, -1, 0) in the palm frame (REP 103: x out of the palm, y toward the
thumb): the hand held thumb up with a cup's axis vertical, the way the wearer holds and
presents an object, and the posture of the shipped node configuration, the demo, the batch
and the design study. Palm down (0, 0, -1) is one ``--gravity 0 0 -1`` away.

No rclpy, no numpy: the core, the CLI and the nodes import this.
"""

from __future__ import annotations

import argparse
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

from handgrasp_ros.exceptions import SettingsError

#: Contact models (:func:`handgrasp_ros.grasp.contact_model.get_model`).
CONTACT_MODELS: tuple[str, ...] = ("frictionless", "hard_finger", "soft_finger")
#: Friction cones the force problems are solved on (``cone``).
CONES: tuple[str, ...] = ("pyramid", "exact")
#: First-contact rules (= :data:`handgrasp_ros.contacts.closure.MODES`, a unit test keeps the two equal).
MODES: tuple[str, ...] = ("any_link", "tip_first")
#: What "holds" means (``stability``): ``produced``, the forces the hand's mechanism produces at
#: the wearer's one pull hold the object (:mod:`handgrasp_ros.holding`); ``weak``, some forces
#: inside the cones balance it with every finger's tension free (the suite's first verdict).
STABILITIES: tuple[str, ...] = ("produced", "weak")
#: How the wearer's pull reaches the fingers (``transmission``): ``hand``, as the hand config says
#: (:attr:`handgrasp_ros.hand.config.HandConfig.transmission`), or one of its kinds.
TRANSMISSION_CHOICES: tuple[str, ...] = ("hand", "whippletree", "independent")
#: ``compute_epsilon`` as the ROS parameter ``epsilon`` names it.
EPSILON_CHOICES: dict[str, bool | None] = {"auto": None, "always": True, "never": False}


@dataclass(frozen=True)
class Spec:
    """How one setting is given, and what it may be.

    Attributes:
        description: what it is, with its unit (the option's help, the parameter's description).
        option: the command-line option (``--mu``); a bool setting is a flag, ``compute_epsilon``
            the pair ``--epsilon`` / ``--no-epsilon``.
        param: the ROS parameter name; empty: not a node parameter (``fold``: contact_node's
            ``s_max`` closes the hand; ``compute_volume``: the verdict does not carry it).
        low, high, low_open, high_open: inclusive (or open) bounds of a number, or of every
            element of a vector.
        choices: the allowed values of a string.
        length: the length of a vector (it must also be non-zero).
        integer: a whole number.
    """

    description: str
    option: str
    param: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None
    integer: bool = False

    def problem(self, value: Any) -> str | None:
        """Why ``value`` is refused (``must be ...``), or None when it is good."""
        if self.choices is not None:
            return None if value in self.choices else "must be one of " + ", ".join(self.choices)
        if self.length is not None:
            try:
                xs = [float(x) for x in value]
            except (TypeError, ValueError):
                return f"must be {self.length} numbers"
            if len(xs) != self.length or not all(math.isfinite(x) for x in xs):
                return f"must be {self.length} finite numbers"
            return None if math.sqrt(sum(x * x for x in xs)) >= 1e-9 else "must be a non-zero direction"
        if self.low is None and self.high is None:
            return None if value is None or isinstance(value, bool) else "must be true or false"
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return "must be a number"
        x = float(value)
        if not math.isfinite(x):
            return "must be finite"
        if self.integer and not x.is_integer():
            return "must be a whole number"
        if self.low is not None and (x < self.low or (self.low_open and x == self.low)):
            return ("must be > " if self.low_open else "must be >= ") + f"{self.low:g}"
        if self.high is not None and (x > self.high or (self.high_open and x == self.high)):
            return ("must be < " if self.high_open else "must be <= ") + f"{self.high:g}"
        return None


def _setting(default: Any, spec: Spec) -> Any:
    return field(default=default, metadata={"spec": spec})


@dataclass(frozen=True)
class GraspSettings:
    """How a grasp is closed and analysed (palm frame, SI units); checked when made.

    Attributes:
        fold: the commanded fold s in [0, 1] (each finger stops at its first contact).
        mode: first-contact rule, ``any_link`` or ``tip_first`` (Hwang 2025's).
        mu: Coulomb friction coefficient.
        model: contact model: ``frictionless``, ``hard_finger`` or ``soft_finger``.
        cone_facets: facets of the inscribed friction pyramid.
        gravity_direction: unit gravity direction in the palm frame (the hand can be
            held in any orientation; (0, -1, 0): thumb up, see the module doc).
        compute_epsilon: True / False / None (only when force closure).
        compute_volume: also the wrench-hull volume (the whole 6-D hull; slower).
        wearer_max_cable_force_N: the wearer's maximum cable force, N.
        fatigue_free_fraction: the fraction of it sustainable without fatigue.
        cone: ``pyramid`` (the linearised cone; a "cannot hold" / "over the limit" is
            confirmed on the exact cone before it is reported) or ``exact`` (the exact
            Coulomb cone, SOCP, throughout); see ``grasp.analysis.analyse_grasp``.
        stability: what "holds" means (:data:`STABILITIES`).
        transmission: how the wearer's pull reaches the fingers (:data:`TRANSMISSION_CHOICES`).

    Raises :class:`~handgrasp_ros.exceptions.SettingsError` naming the first bad field.
    """

    fold: float = _setting(1.0, Spec("commanded fold s (1: close fully; each finger stops at its first contact)",
                                     "--fold", low=0.0, high=1.0))
    mode: str = _setting("any_link", Spec(
        "first-contact rule: any link may touch first, or the fingertip link must (the rule of Hwang 2025)",
        "--mode", "mode", choices=MODES))
    mu: float = _setting(0.5, Spec("Coulomb friction coefficient at every contact (dimensionless)", "--mu", "mu",
                                   low=0.0, high=10.0))
    model: str = _setting("hard_finger", Spec("contact model of every contact", "--contact-model", "contact_model",
                                              choices=CONTACT_MODELS))
    cone_facets: int = _setting(8, Spec("facets of the inscribed friction pyramid", "--cone-facets", "cone_facets",
                                        low=3, high=1024, integer=True))
    gravity_direction: tuple[float, float, float] = _setting((0.0, -1.0, 0.0), Spec(
        "direction of gravity in the palm frame (normalised; magnitude 9.80665 m/s^2; 0 -1 0: thumb up)",
        "--gravity", "gravity_direction", length=3))
    compute_epsilon: bool | None = _setting(None, Spec(
        "epsilon quality: when force closure (auto), always or never", "--epsilon", "epsilon"))
    compute_volume: bool = _setting(False, Spec("also the wrench-hull volume (the whole 6-D hull; slower)",
                                                "--volume"))
    wearer_max_cable_force_N: float = _setting(200.0, Spec(
        "the wearer's maximum cable force, N", "--wearer-max-force", "wearer_max_cable_force_N",
        low=0.0, high=5000.0, low_open=True))
    fatigue_free_fraction: float = _setting(0.2, Spec(
        "fraction of the maximum the wearer sustains without fatigue (limit = fraction x maximum)",
        "--fatigue-fraction", "fatigue_free_fraction", low=0.0, high=1.0, low_open=True))
    cone: str = _setting("pyramid", Spec(
        "friction cone of the force problems: the inscribed pyramid (every 'cannot hold' or 'over the limit' "
        "confirmed on the exact cone) or the exact Coulomb cone (SOCP) throughout", "--cone", "cone", choices=CONES))
    stability: str = _setting("weak", Spec(
        "what holds means: the forces the hand's mechanism produces at the wearer's one pull hold the object "
        "(produced), or some cone forces balance it with every finger's tension free (weak)",
        "--stability", "stability", choices=STABILITIES))
    transmission: str = _setting("hand", Spec(
        "how the wearer's pull reaches the fingers: as the hand config says (hand), fixed shares (whippletree) "
        "or every finger's tension free (independent, a lower bound)", "--transmission", "transmission",
        choices=TRANSMISSION_CHOICES))

    def __post_init__(self) -> None:
        for name, spec in SPECS.items():
            why = spec.problem(getattr(self, name))
            if why is not None:
                raise SettingsError(f"{name} {why}, got {getattr(self, name)!r}")
        object.__setattr__(self, "gravity_direction", tuple(float(x) for x in self.gravity_direction))

    def with_(self, **changes) -> GraspSettings:
        return replace(self, **changes)

    @property
    def limit_N(self) -> float:
        """The wearer's fatigue-free cable limit, N (fraction x maximum)."""
        return self.fatigue_free_fraction * self.wearer_max_cable_force_N


#: field name -> its :class:`Spec`, in field order.
SPECS: dict[str, Spec] = {f.name: f.metadata["spec"] for f in fields(GraspSettings)}
#: The defaults, one place.
DEFAULTS = GraspSettings()


def _dest(name: str) -> str:
    return "settings_" + name


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add one option per setting (:data:`SPECS`) to ``parser``; read them with :func:`from_args`."""
    for name, spec in SPECS.items():
        default = getattr(DEFAULTS, name)
        shown = " ".join(f"{x:g}" for x in default) if isinstance(default, tuple) else default
        if name == "compute_epsilon":
            eps = parser.add_mutually_exclusive_group()
            eps.add_argument("--epsilon", dest=_dest(name), action="store_true", default=None,
                             help="always compute epsilon (default: only when force closure)")
            eps.add_argument("--no-epsilon", dest=_dest(name), action="store_false", help="never compute epsilon")
        elif isinstance(default, bool):
            parser.add_argument(spec.option, dest=_dest(name), action="store_true", help=spec.description)
        elif spec.length is not None:
            parser.add_argument(spec.option, dest=_dest(name), nargs=spec.length, type=float, default=default,
                                metavar=("GX", "GY", "GZ"), help=f"{spec.description} (default {shown})")
        elif spec.choices is not None:
            parser.add_argument(spec.option, dest=_dest(name), choices=spec.choices, default=default,
                                help=f"{spec.description} (default {shown})")
        else:
            parser.add_argument(spec.option, dest=_dest(name), type=type(default), default=default,
                                help=f"{spec.description} (default {shown})")


def from_args(args: argparse.Namespace) -> GraspSettings:
    """The settings of options added by :func:`add_arguments`; SettingsError naming the option."""
    values = {name: getattr(args, _dest(name)) for name in SPECS}
    for name, spec in SPECS.items():
        why = spec.problem(values[name])
        if why is not None:
            shown = list(values[name]) if isinstance(values[name], (list, tuple)) else values[name]
            raise SettingsError(f"{spec.option} {why}, got {shown}")
    return GraspSettings(**values)


#: ROS parameter name -> field name (the settings that are node parameters).
PARAMETER_FIELDS: dict[str, str] = {spec.param: name for name, spec in SPECS.items() if spec.param}


def parameter_default(name: str) -> Any:
    """The ROS parameter default of the setting ``name`` (field name): a list for a vector,
    ``auto`` / ``always`` / ``never`` for ``compute_epsilon``."""
    v = getattr(DEFAULTS, name)
    if name == "compute_epsilon":
        return next(k for k, e in EPSILON_CHOICES.items() if e is v)
    return list(v) if isinstance(v, tuple) else v


def parameter_choices(name: str) -> tuple[str, ...] | None:
    """The choices of the setting's ROS parameter (``epsilon``'s are words)."""
    return tuple(EPSILON_CHOICES) if name == "compute_epsilon" else SPECS[name].choices


def from_parameters(values: Mapping[str, Any]) -> GraspSettings:
    """The settings of a node's parameter values (ROS names, :data:`PARAMETER_FIELDS`); a setting
    the node does not declare keeps its default. SettingsError naming the parameter."""
    out: dict[str, Any] = {}
    for param, name in PARAMETER_FIELDS.items():
        if param not in values:
            continue
        v = values[param]
        if name == "compute_epsilon":
            if v not in EPSILON_CHOICES:
                raise SettingsError(f"parameter {param} must be one of {', '.join(EPSILON_CHOICES)}, got {v!r}")
            v = EPSILON_CHOICES[v]
        elif isinstance(v, (list, tuple)):
            v = tuple(float(x) for x in v)
        why = SPECS[name].problem(v)
        if why is not None:
            raise SettingsError(f"parameter {param} {why}, got {v!r}")
        out[name] = v
    return GraspSettings(**out)


__all__ = ["CONES", "CONTACT_MODELS", "DEFAULTS", "EPSILON_CHOICES", "MODES", "PARAMETER_FIELDS", "SPECS",
           "STABILITIES", "TRANSMISSION_CHOICES",
           "GraspSettings", "Spec", "add_arguments", "from_args", "from_parameters", "parameter_choices",
           "parameter_default"]
