"""Node parameters: typed descriptors with ranges and choices, one validation callback.

Every node of the suite lists its parameters as :class:`Param` descriptors and hands them to
a :class:`ParameterSet`, which

* declares them (type from the default; the description, the choices and, for a read-only
  parameter, why, are in the ROS ``ParameterDescriptor``; a number's range is its
  ``floating_point_range`` / ``integer_range``, the prose ``additional_constraints`` says only
  what those cannot: an open or a missing bound, a vector's rule, finite), so
  ``ros2 param describe`` and rqt_reconfigure show them;
* checks the start-up values (a params file, ``-p name:=value``): a bad one stops the node
  with one line naming the parameter and the reason (:class:`ParameterError`, exit code 2);
* at run time (``ros2 param set``, the SetParameters services) refuses a bad value with
  ``SetParametersResult(successful=False, reason=...)``: out of range, not one of the choices,
  not finite, a vector of the wrong length, or a read-only parameter (the reason says why it
  is read-only); a good value is applied by the node's handlers (:meth:`ParameterSet.on_change`)
  before the call returns, so the next output shows it.

A handler is two-phase: ``prepare(values, changed)`` gets every parameter's value after the
change and raises :class:`~handgrasp_ros.exceptions.HandgraspError` to refuse it (nothing
applied), otherwise returns a ``commit()`` that applies it; the commits of one call run only
after every handler prepared, so a refused batch changes nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, ParameterUninitializedException
from rclpy.parameter import Parameter

from handgrasp_ros.exceptions import ConfigError, HandgraspError
from handgrasp_ros.settings import SPECS, parameter_choices, parameter_default

Prepare = Callable[[dict[str, Any], set[str]], Callable[[], None] | None]


class ParameterError(ConfigError):
    """A parameter value that is refused: names the parameter and the reason."""


@dataclass(frozen=True)
class Param:
    """One node parameter.

    Attributes:
        name: the ROS parameter name.
        default: the code default (its Python type gives the ROS type: bool, int, float, str,
            a list of floats, a list of str); a :class:`rclpy.parameter.Parameter.Type` for a
            parameter without a default (e.g. ``STRING_ARRAY``: "not given" = empty).
        description: what it is, with its unit.
        low, high: inclusive bounds of a number (or of every element of a float vector).
        low_open, high_open: the bound itself is excluded.
        choices: the allowed values of a string.
        length: the length a vector must have.
        nonzero: a vector must have a norm > 1e-9.
        read_only: when non-empty, why the parameter cannot change at run time (it is read at
            start-up only); setting it at run time is refused with this reason.
    """

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None
    nonzero: bool = False
    read_only: str = ""

    @property
    def constraints(self) -> str:
        """The rule a value must follow, in words."""
        return "; ".join(self._rules(with_range=True))

    def _rules(self, with_range: bool) -> list[str]:
        parts = []
        if with_range and (self.low is not None or self.high is not None):
            lo = "(" if self.low_open else "["
            hi = ")" if self.high_open else "]"
            a = "-inf" if self.low is None else f"{self.low:g}"
            b = "inf" if self.high is None else f"{self.high:g}"
            parts.append(f"in {lo}{a}, {b}{hi}")
        if self.choices is not None:
            parts.append("one of " + ", ".join(repr(c) for c in self.choices))
        if self.length is not None:
            parts.append(f"{self.length} elements")
        if self.nonzero:
            parts.append("non-zero")
        if isinstance(self.default, float) or self._is_float_vector:
            parts.append("finite")
        return parts

    @property
    def _is_float_vector(self) -> bool:
        return isinstance(self.default, (list, tuple)) and all(isinstance(x, float) for x in self.default) \
            and len(self.default) > 0

    @property
    def ros_range(self) -> FloatingPointRange | IntegerRange | None:
        """The descriptor's range: a scalar number with both bounds (ROS ranges are inclusive
        and finite, and apply to scalars only; an open bound stays a bound, the prose says it
        is open)."""
        if self.low is None or self.high is None or isinstance(self.default, bool):
            return None
        if isinstance(self.default, int):
            return IntegerRange(from_value=math.ceil(self.low), to_value=math.floor(self.high), step=0)
        if isinstance(self.default, float):
            return FloatingPointRange(from_value=float(self.low), to_value=float(self.high), step=0.0)
        return None

    def descriptor(self) -> ParameterDescriptor:
        """The ROS descriptor: the description; the range as ``floating_point_range`` /
        ``integer_range`` (``ros2 param describe`` prints it, rqt_reconfigure makes it a
        slider); ``additional_constraints`` says what a range cannot (an open bound, one bound
        only, a vector's elements, choices, length, non-zero, finite)."""
        text = self.description + (f" (read-only: {self.read_only})" if self.read_only else "")
        r = self.ros_range
        exact = r is not None and not (self.low_open or self.high_open)
        d = ParameterDescriptor(name=self.name, description=text,
                                additional_constraints="; ".join(self._rules(with_range=not exact)))
        if isinstance(r, FloatingPointRange):
            d.floating_point_range = [r]
        elif isinstance(r, IntegerRange):
            d.integer_range = [r]
        return d

    def check(self, value: Any) -> None:
        """Raise :class:`ParameterError` when ``value`` breaks this parameter's rule."""
        def bad(why: str) -> ParameterError:
            return ParameterError(f"parameter {self.name} {why}, got {value!r}")

        if value is None:
            return  # a typed parameter without a value ("not given")
        if isinstance(value, bool):
            return
        if isinstance(value, (int, float)):
            self._check_number(float(value), bad)
        elif isinstance(value, str):
            if self.choices is not None and value not in self.choices:
                raise bad("must be one of " + ", ".join(repr(c) for c in self.choices))
        else:  # an array
            seq = list(value)
            if self.length is not None and len(seq) != self.length:
                raise bad(f"must have {self.length} elements")
            if seq and isinstance(seq[0], (int, float)) and not isinstance(seq[0], bool):
                for x in seq:
                    self._check_number(float(x), bad)
                if self.nonzero and math.sqrt(sum(float(x) ** 2 for x in seq)) < 1e-9:
                    raise bad("must be non-zero")

    def _check_number(self, x: float, bad) -> None:
        if not math.isfinite(x):
            raise bad("must be finite")
        if self.low is not None and (x < self.low or (self.low_open and x == self.low)):
            raise bad("must be " + ("> " if self.low_open else ">= ") + f"{self.low:g}")
        if self.high is not None and (x > self.high or (self.high_open and x == self.high)):
            raise bad("must be " + ("< " if self.high_open else "<= ") + f"{self.high:g}")


def _plain(value: Any) -> Any:
    """A parameter value as plain Python (arrays from rclpy are array.array or numpy)."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return [x if isinstance(x, str) else (float(x) if isinstance(x, float) else x) for x in value]


class ParameterSet:
    """The declared parameters of one node, checked at start-up and on every change.

    Raises :class:`ParameterError` from the constructor when a start-up value is refused.
    """

    def __init__(self, node, params: Iterable[Param]) -> None:
        self._node = node
        self.params: dict[str, Param] = {}
        self._handlers: list[tuple[frozenset[str], Prepare]] = []
        self._internal = False
        #: id of a stand-in parameter of :meth:`_pre_set` -> the reason its value was refused.
        self._refused: dict[int, str] = {}
        for p in params:
            self.add(p)
        node.add_pre_set_parameters_callback(self._pre_set)
        node.add_on_set_parameters_callback(self._on_set)

    def add(self, p: Param) -> None:
        """Declare ``p`` on the node and check its start-up value."""
        if p.name in self.params:
            return
        # Declared without its range first: rclpy would refuse an out-of-range start-up value
        # with its own words; the range is added once our check has passed the value.
        descriptor = p.descriptor()
        plain = ParameterDescriptor(name=p.name, description=descriptor.description,
                                    additional_constraints=descriptor.additional_constraints)
        try:
            self._node.declare_parameter(p.name, p.default, plain)
        except InvalidParameterTypeException as e:
            kind = type(p.default).__name__ if not isinstance(p.default, list) else "list of floats"
            raise ParameterError(f"parameter {p.name} must be a {kind} (write floats as 0.0, not 0): {e}") from None
        self.params[p.name] = p
        p.check(self.value(p.name))
        if descriptor.floating_point_range or descriptor.integer_range:
            descriptor.type = self._node.describe_parameter(p.name).type  # the declared type
            self._node.set_descriptor(p.name, descriptor)

    def value(self, name: str) -> Any:
        try:
            return _plain(self._node.get_parameter(name).value)
        except ParameterUninitializedException:
            return None

    def values(self) -> dict[str, Any]:
        return {name: self.value(name) for name in self.params}

    def __getitem__(self, name: str) -> Any:
        return self.value(name)

    def on_change(self, names: Iterable[str], prepare: Prepare) -> None:
        """Call ``prepare(values, changed)`` when any of ``names`` is set at run time (see module doc)."""
        names = frozenset(names)
        unknown = names - set(self.params)
        if unknown:
            raise ValueError(f"handler for undeclared parameters {sorted(unknown)}")
        self._handlers.append((names, prepare))

    def set_internal(self, values: dict[str, Any]) -> SetParametersResult:
        """Set parameters from inside the node (e.g. mirrored from another node), read-only ones included."""
        self._internal = True
        try:
            params = [Parameter(k, value=v) for k, v in values.items() if k in self.params]
            return self._node.set_parameters_atomically(params)
        finally:
            self._internal = False

    def _pre_set(self, parameters: Sequence[Parameter]) -> list[Parameter]:
        """Check every number against our rule before rclpy checks it against the descriptor's
        range: a refused one is replaced by its current value (which is in range) and
        :meth:`_on_set` refuses the change with our reason (rclpy's own would be
        "out of range Min: ..."; a NaN is "not finite" here)."""
        self._refused = {}
        out = []
        for p in parameters:
            spec = self.params.get(p.name)
            ranged = spec is not None and spec.ros_range is not None and not (spec.read_only and not self._internal)
            # (a value of the wrong type passes through: rclpy refuses it with the types)
            if ranged and p.type_.value == self._node.describe_parameter(p.name).type:
                try:
                    spec.check(_plain(p.value))
                except ParameterError as e:
                    p = Parameter(p.name, p.type_, self.value(p.name))
                    self._refused[id(p)] = str(e)
            out.append(p)
        return out

    def _on_set(self, parameters: Sequence[Parameter]) -> SetParametersResult:
        refused, self._refused = self._refused, {}
        reason = next((refused[id(p)] for p in parameters if id(p) in refused), None)
        if reason is not None:
            return SetParametersResult(successful=False, reason=reason)
        changes: dict[str, Any] = {}
        for p in parameters:
            spec = self.params.get(p.name)
            if spec is None:
                continue  # not ours (use_sim_time, or declared elsewhere)
            if spec.read_only and not self._internal:
                return SetParametersResult(successful=False,
                                           reason=f"parameter {p.name} is read-only: {spec.read_only}")
            value = _plain(p.value)
            try:
                spec.check(value)
            except ParameterError as e:
                return SetParametersResult(successful=False, reason=str(e))
            changes[p.name] = value
        if not changes:
            return SetParametersResult(successful=True)
        values = self.values()
        values.update(changes)
        changed = set(changes)
        commits = []
        try:
            for names, prepare in self._handlers:
                if names & changed:
                    commit = prepare(values, changed)
                    if commit is not None:
                        commits.append(commit)
        except HandgraspError as e:
            return SetParametersResult(successful=False, reason=str(e))
        for commit in commits:
            commit()
        if not self._internal:
            self._node.get_logger().info(
                "parameters applied: " + ", ".join(f"{k} = {v!r}" for k, v in sorted(changes.items())))
        return SetParametersResult(successful=True)


# ---------------------------------------------------------------------------------------------
# Parameters shared by several nodes (one definition; the values come from the `/**:` section
# of config/handgrasp.yaml).

HAND_CONFIG_READ_ONLY = "the hand model (URDF, kinematics) is built at start-up: restart the node with another hand_config"

HAND_CONFIG = Param("hand_config", "", "path of the hand config YAML; empty: the package's config/raptor_hand.yaml",
                    read_only=HAND_CONFIG_READ_ONLY)


def setting_param(name: str) -> Param:
    """The node parameter of the grasp setting ``name`` (a field of
    :class:`~handgrasp_ros.settings.GraspSettings`): its ROS name, default, description and
    range or choices all come from :data:`handgrasp_ros.settings.SPECS`."""
    spec = SPECS[name]
    return Param(spec.param, parameter_default(name), spec.description, low=spec.low, high=spec.high,
                 low_open=spec.low_open, high_open=spec.high_open, choices=parameter_choices(name),
                 length=spec.length, nonzero=spec.length is not None)


# The grasp settings the nodes share (grasp_node, grasp_planner_node; mode also contact_node).
MU = setting_param("mu")
CONE_FACETS = setting_param("cone_facets")
CONTACT_MODEL = setting_param("model")
CONE = setting_param("cone")
GRAVITY_DIRECTION = setting_param("gravity_direction")
EPSILON = setting_param("compute_epsilon")
MODE = setting_param("mode")
WEARER_MAX_CABLE_FORCE = setting_param("wearer_max_cable_force_N")
FATIGUE_FREE_FRACTION = setting_param("fatigue_free_fraction")
STABILITY = setting_param("stability")
TRANSMISSION = setting_param("transmission")
OBJECT_SOURCE = Param(
    "object_source", "/contact_node",
    "node whose object parameters this node follows (the one place to change the object at run time); "
    "empty: this node's own object parameters are writable",
    read_only="the node subscribes to the object owner's parameter events at start-up")
