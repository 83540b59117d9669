"""The grasp settings are defined once (handgrasp_ros/settings.py): every tool takes every setting,
with the same default, range and check."""

from __future__ import annotations

import dataclasses

import pytest
import yaml

from handgrasp_ros.exceptions import SettingsError
from handgrasp_ros.settings import DEFAULTS, PARAMETER_FIELDS, SPECS, GraspSettings, from_args, from_parameters

#: The command-line tools that judge grasps.
PARSERS = {
    "evaluate": ("handgrasp_ros.cli.evaluate", "build_parser", ["sphere:radius=0.03"]),
    "batch": ("handgrasp_ros.cli.evaluate", "build_batch_parser", []),
    "plan": ("handgrasp_ros.cli.plan", "build_parser", ["sphere:radius=0.03"]),
    "study": ("handgrasp_ros.cli.study", "build_parser", ["sphere:radius=0.03"]),
}


def _parse(tool: str, extra: list[str]):
    import importlib

    module, builder, positional = PARSERS[tool]
    return getattr(importlib.import_module(module), builder)().parse_args(positional + extra)


@pytest.mark.parametrize("tool", sorted(PARSERS))
def test_every_tool_defaults_to_the_one_set_of_defaults(tool):
    assert from_args(_parse(tool, [])) == DEFAULTS
    assert DEFAULTS.gravity_direction == (0.0, -1.0, 0.0)  # thumb up (the module doc says why)


@pytest.mark.parametrize("tool", sorted(PARSERS))
def test_every_tool_takes_every_setting(tool):
    given = ["--fold", "0.9", "--mode", "tip_first", "--mu", "0.3", "--contact-model", "soft_finger",
             "--cone-facets", "6", "--gravity", "0", "0", "-1", "--no-epsilon", "--volume", "--wearer-max-force", "150",
             "--fatigue-fraction", "0.3", "--cone", "exact", "--stability", "produced", "--transmission", "independent"]
    s = from_args(_parse(tool, given))
    assert s == GraspSettings(fold=0.9, mode="tip_first", mu=0.3, model="soft_finger", cone_facets=6,
                              gravity_direction=(0.0, 0.0, -1.0), compute_epsilon=False, compute_volume=True,
                              wearer_max_cable_force_N=150.0, fatigue_free_fraction=0.3, cone="exact",
                              stability="produced", transmission="independent")
    assert {f.name for f in dataclasses.fields(s) if getattr(s, f.name) == getattr(DEFAULTS, f.name)} == set()


@pytest.mark.parametrize("extra, why", [
    (["--mu", "-0.1"], "--mu must be >= 0, got -0.1"),
    (["--mu", "nan"], "--mu must be finite, got nan"),
    (["--fold", "1.5"], "--fold must be <= 1, got 1.5"),
    (["--cone-facets", "2"], "--cone-facets must be >= 3, got 2"),
    (["--gravity", "0", "0", "0"], "--gravity must be a non-zero direction, got [0.0, 0.0, 0.0]"),
    (["--fatigue-fraction", "0"], "--fatigue-fraction must be > 0, got 0.0"),
    (["--wearer-max-force", "-5"], "--wearer-max-force must be > 0, got -5.0"),
])
def test_a_bad_option_is_one_error_naming_it(extra, why):
    with pytest.raises(SettingsError) as e:
        from_args(_parse("plan", extra))
    assert str(e.value) == why


def test_the_core_checks_each_field_by_name():
    with pytest.raises(SettingsError, match=r"^mu must be >= 0, got -1$"):
        GraspSettings(mu=-1)
    with pytest.raises(SettingsError, match=r"^cone must be one of pyramid, exact, got 'round'$"):
        DEFAULTS.with_(cone="round")
    with pytest.raises(SettingsError, match=r"^cone_facets must be a whole number"):
        GraspSettings(cone_facets=7.5)


def test_nodes_build_the_settings_from_their_parameters():
    from handgrasp_ros.nodes import grasp_node, grasp_planner_node

    for module in (grasp_node, grasp_planner_node):
        declared = {p.name: p for p in module.PARAMETERS}
        # every setting that is a node parameter, the planner's cone and epsilon included
        assert set(PARAMETER_FIELDS) - {"mode"} <= set(declared), module.__name__
        assert from_parameters({n: p.default for n, p in declared.items()}) == DEFAULTS
    values = {p.name: p.default for p in grasp_planner_node.PARAMETERS}
    settings, _, _ = grasp_planner_node.request_from_values({**values, "cone": "exact", "epsilon": "always"})
    assert settings.cone == "exact" and settings.compute_epsilon is True
    s = grasp_node.settings_from_values({**{p.name: p.default for p in grasp_node.PARAMETERS}, "epsilon": "never",
                                         "gravity_direction": [0.0, 0.0, -2.0]})
    assert s.compute_epsilon is False and s.gravity_direction == (0.0, 0.0, -2.0)


def test_node_parameters_carry_the_settings_ranges(repo):
    from handgrasp_ros.nodes.parameters import setting_param

    for param, name in PARAMETER_FIELDS.items():
        p, spec = setting_param(name), SPECS[name]
        assert p.name == param and (p.low, p.high, p.low_open, p.high_open) == (spec.low, spec.high, spec.low_open,
                                                                               spec.high_open)
    shared = yaml.safe_load((repo / "config" / "handgrasp.yaml").read_text())["/**"]["ros__parameters"]
    assert tuple(shared["gravity_direction"]) == DEFAULTS.gravity_direction
    assert shared["cone"] == DEFAULTS.cone and shared["epsilon"] == "auto"
    assert shared["stability"] == DEFAULTS.stability and shared["transmission"] == DEFAULTS.transmission
