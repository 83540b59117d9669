"""Node parameters: descriptors and checks, the shared configuration, the launch file (no DDS traffic)."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import math
import re
import subprocess
import sys

import pytest
import yaml

from handgrasp_ros.nodes.object_input import MAX_MESH_TRIANGLES_PARAM
from handgrasp_ros.nodes.object_params import OBJECT_PARAMS
from handgrasp_ros.nodes.parameters import (
    CONE_FACETS,
    GRAVITY_DIRECTION,
    MU,
    OBJECT_SOURCE,
    Param,
    ParameterError,
)
from handgrasp_ros.resources import node_parameters
from handgrasp_ros.tools.launch_file import LaunchFileError, read_launch_file

NODES = ("cable_node", "kinematics_node", "contact_node", "grasp_node", "rerun_node", "bag_player", "bag_recorder",
         "grasp_planner_node")
#: Nodes whose ObjectInput adds the object parameters (and, when following, object_source).
OBJECT_OWNER, OBJECT_FOLLOWERS = ("contact_node",), ("grasp_node", "rerun_node", "grasp_planner_node")


def declared(node: str) -> dict[str, Param]:
    """Every parameter the node declares: its PARAMETERS plus the object parameters (and the
    bound on received meshes) of ObjectInput."""
    params = {p.name: p for p in importlib.import_module(f"handgrasp_ros.nodes.{node}").PARAMETERS}
    if node in OBJECT_OWNER + OBJECT_FOLLOWERS:
        params.update({p.name: p for p in OBJECT_PARAMS})
        params[MAX_MESH_TRIANGLES_PARAM.name] = MAX_MESH_TRIANGLES_PARAM
    if node in OBJECT_FOLLOWERS:
        params[OBJECT_SOURCE.name] = OBJECT_SOURCE
    return params


def _same(a, b) -> bool:
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0)
    return a == b and type(a) is type(b)


@pytest.mark.parametrize("node", NODES)
def test_code_defaults_equal_the_shared_yaml(repo, node):
    doc = yaml.safe_load((repo / "config" / "handgrasp.yaml").read_text())
    specs = declared(node)
    own = doc[node]["ros__parameters"]
    assert set(own) <= set(specs), f"{node} section has keys {sorted(set(own) - set(specs))} the node does not declare"
    values = node_parameters(node, repo / "config" / "handgrasp.yaml")
    for name, p in specs.items():
        if not isinstance(p.default, (bool, int, float, str, list)):
            continue  # typed, no default (e.g. bag_player's topics): not given = empty
        if name == "topics":
            continue  # bag_recorder: the suite's topic list (too long to repeat; a comment says so)
        assert name in values, f"{node}: {name} is not in config/handgrasp.yaml"
        assert _same(values[name], p.default), f"{node}: {name} = {values[name]!r} in the YAML, {p.default!r} in code"
        p.check(values[name])


def test_every_shared_key_is_declared_by_a_node(repo):
    shared = yaml.safe_load((repo / "config" / "handgrasp.yaml").read_text())["/**"]["ros__parameters"]
    every = set().union(*(declared(n) for n in NODES))
    assert set(shared) <= every, sorted(set(shared) - every)
    # What several nodes share is written once: in /**, not in a node's section.
    for name in ("mu", "cone_facets", "gravity_direction", "contact_model", "hand_config", "shape", "mass", "position",
                 "mode", "wearer_max_cable_force_N", "fatigue_free_fraction"):
        assert name in shared
    doc = yaml.safe_load((repo / "config" / "handgrasp.yaml").read_text())
    for node in NODES:
        own = (doc.get(node) or {}).get("ros__parameters", {})
        twice = {name for name in own if sum(name in declared(n) for n in NODES) > 1}
        assert not twice, f"{node}'s section repeats shared parameters {sorted(twice)}: they belong in /**"


def test_mode_choices_are_the_first_contact_modes():
    from handgrasp_ros.contacts import MODES
    from handgrasp_ros.nodes.parameters import MODE

    assert MODE.choices == MODES


def test_shared_parameters_have_one_descriptor():
    """A parameter several nodes declare is one Param (same range, choices, default) in each of them."""
    by_name: dict[str, set] = {}
    for node in NODES:
        for name, p in declared(node).items():
            by_name.setdefault(name, set()).add(repr(dataclasses.replace(p, read_only="")))
    for name in ("mu", "cone_facets", "gravity_direction", "contact_model", "mode", "wearer_max_cable_force_N",
                 "fatigue_free_fraction"):
        assert len(by_name[name]) == 1, f"{name} is declared differently by different nodes: {by_name[name]}"


@pytest.mark.parametrize("param, value, why", [
    (MU, float("nan"), "finite"),
    (MU, -0.1, ">= 0"),
    (MU, float("inf"), "finite"),
    (CONE_FACETS, 2, ">= 3"),
    (GRAVITY_DIRECTION, [0.0, 0.0, 0.0], "non-zero"),
    (GRAVITY_DIRECTION, [0.0, -1.0], "3 elements"),
    (GRAVITY_DIRECTION, [0.0, float("nan"), 1.0], "finite"),
    (Param("profile", "", "", choices=("", "hold")), "bogus", "one of"),
    (Param("rate_hz", 100.0, "", low=0.0, low_open=True), -1.0, "> 0"),
    (Param("rate_hz", 100.0, "", low=0.0, low_open=True), 0.0, "> 0"),
    (Param("s_max", 1.0, "", low=0.0, high=1.0, low_open=True), 1.5, "<= 1"),
])
def test_bad_values_are_refused_with_the_reason(param, value, why):
    with pytest.raises(ParameterError, match=re.escape(why)) as e:
        param.check(value)
    assert param.name in str(e.value)


@pytest.mark.parametrize("param, value", [(MU, 0.0), (MU, 0.1), (CONE_FACETS, 3), (GRAVITY_DIRECTION, [0.0, 0.0, -2.0])])
def test_good_values_pass(param, value):
    param.check(value)


def test_parameter_set_validates_applies_and_refuses_read_only():
    """The one callback on a real rclpy node (in-process, no DDS traffic needed)."""
    import rclpy
    from rclpy.parameter import Parameter

    from handgrasp_ros.nodes.parameters import HAND_CONFIG, ParameterSet

    ctx = rclpy.Context()
    rclpy.init(args=["--ros-args", "-p", "mu:=0.3"], context=ctx)
    try:
        node = rclpy.create_node("parameter_set_test", context=ctx)
        ps = ParameterSet(node, (HAND_CONFIG, MU, GRAVITY_DIRECTION))
        assert ps["mu"] == 0.3  # the start-up override
        applied = []
        ps.on_change(("mu", "gravity_direction"), lambda values, changed: lambda: applied.append(dict(values)))
        r = node.set_parameters([Parameter("mu", value=float("nan"))])[0]
        assert not r.successful and "finite" in r.reason and ps["mu"] == 0.3
        r = node.set_parameters([Parameter("gravity_direction", value=[0.0, 0.0, 0.0])])[0]
        assert not r.successful and "non-zero" in r.reason
        r = node.set_parameters([Parameter("hand_config", value="/tmp/other.yaml")])[0]
        assert not r.successful and "read-only" in r.reason and "restart" in r.reason
        assert applied == []
        r = node.set_parameters([Parameter("mu", value=0.1)])[0]
        assert r.successful and ps["mu"] == 0.1 and applied[-1]["mu"] == 0.1
        # A batch with one bad value changes nothing.
        r = node.set_parameters_atomically([Parameter("mu", value=0.2), Parameter("gravity_direction", value=[1.0])])
        assert not r.successful and ps["mu"] == 0.1 and len(applied) == 1
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


def test_a_bad_start_up_value_stops_the_node_with_one_line(repo):
    cmd = [sys.executable, "-m", "handgrasp_ros.nodes.grasp_node", "--ros-args", "-p", "cone_facets:=2"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=repo)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == "grasp_node: error: parameter cone_facets must be >= 3, got 2"


def test_an_unparsable_params_file_is_one_line_not_a_traceback(repo, tmp_path):
    bad = tmp_path / "rerun_node.yaml"
    bad.write_text("rerun_node:\n  ros__parameters:\n    position: [0.0, 1, 'x']\n")
    cmd = [sys.executable, "-m", "handgrasp_ros.nodes.rerun_node", "--ros-args", "--params-file", str(bad)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=repo)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]  # (rcl logs its own "[ERROR] ... [rcl]" line first)
    assert last.startswith("rerun_node: error: cannot read the ROS arguments / params file: Couldn't parse params file")
    assert "Sequence should be of same type" in last


# ------------------------------------------------------------------ the launch file (checked, not launched)
def _console_scripts(repo) -> dict[str, str]:
    tree = ast.parse((repo / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "NODES":
            return ast.literal_eval(node.value)
    raise AssertionError("setup.py has no NODES")


def test_launch_file_is_consistent_with_the_package(repo):
    desc = read_launch_file(repo / "launch" / "handgrasp.launch.xml")
    scripts = _console_scripts(repo)
    used: set[str] = set()
    nodes = desc.nodes(used=used)
    assert [n.exec for n in nodes] == ["cable_node", "kinematics_node", "contact_node", "grasp_node", "rerun_node",
                                       "grasp_planner_node"]
    for n in nodes:
        assert n.pkg == "handgrasp_ros"
        assert scripts[n.exec] == f"{n.module}:main"
        assert n.params_files, n.exec
        for f in n.params_files:
            assert f.is_file(), f
            doc = yaml.safe_load(f.read_text())
            values = {**doc.get("/**", {}).get("ros__parameters", {}),
                      **doc.get(n.name, {}).get("ros__parameters", {})}
            names = declared(n.exec)
            for k, v in values.items():
                if k in names:
                    names[k].check(v)
    assert used == set(desc.arguments), f"arguments never used: {set(desc.arguments) - used}"
    assert "rerun_node" not in [n.exec for n in desc.nodes({"rerun": "false"})]
    assert [n.exec for n in desc.nodes({"planner": "false"})] == [n.exec for n in nodes][:-1]
    rerun = [n for n in desc.nodes({"rerun_save": "/tmp/x.rrd"}) if n.exec == "rerun_node"][0]
    assert rerun.params == {"save": "/tmp/x.rrd"}
    assert rerun.params_files[-1] == desc.nodes()[0].params_files[0]  # default object = the shared file
    box = [n for n in desc.nodes({"object": str(repo / "config" / "object_box.yaml")}) if n.exec == "contact_node"][0]
    assert box.params_files[-1].name == "object_box.yaml"
    with pytest.raises(LaunchFileError, match="unknown launch arguments"):
        desc.nodes({"objekt": "x"})


def test_every_params_file_loads_in_rcl(repo):
    """rcl's own parser (the one --params-file uses) reads every shipped params file."""
    import rclpy

    for f in sorted((repo / "config").glob("*.yaml")):
        if f.name in ("raptor_hand.yaml", "demo.yaml", "variants.yaml"):
            continue  # not params files
        ctx = rclpy.Context()
        rclpy.init(args=["--ros-args", "--params-file", str(f)], context=ctx)
        rclpy.shutdown(context=ctx)


def test_setup_installs_the_launch_file(repo):
    text = (repo / "setup.py").read_text()
    assert '("share/" + package_name + "/launch", glob("launch/*.launch.xml"))' in text


def test_the_demo_has_no_list_of_nodes_of_its_own(repo):
    """One list of nodes: the demo reads the launch file (no second list to keep in step)."""
    src = (repo / "handgrasp_ros" / "tools" / "demo.py").read_text()
    assert "read_launch_file()" in src
    for name in ("cable_node", "kinematics_node"):
        assert f'"{name}"' not in src


def test_ranges_are_in_the_descriptor_and_the_prose_says_the_rest():
    """``ros2 param describe`` / rqt_reconfigure read the range from floating_point_range /
    integer_range; additional_constraints keeps only what a ROS range cannot say."""
    from handgrasp_ros.nodes.parameters import FATIGUE_FREE_FRACTION

    mu = MU.descriptor()
    assert [(r.from_value, r.to_value, r.step) for r in mu.floating_point_range] == [(0.0, 10.0, 0.0)]
    assert not mu.integer_range and mu.additional_constraints == "finite"
    facets = CONE_FACETS.descriptor()
    assert [(r.from_value, r.to_value) for r in facets.integer_range] == [(3, 1024)] and not facets.floating_point_range
    assert facets.additional_constraints == ""
    ff = FATIGUE_FREE_FRACTION.descriptor()  # (0, 1]: the range is [0, 1], the open end is prose
    assert [(r.from_value, r.to_value) for r in ff.floating_point_range] == [(0.0, 1.0)]
    assert ff.additional_constraints == "in (0, 1]; finite"
    g = GRAVITY_DIRECTION.descriptor()  # a vector: ROS ranges are for scalars
    assert not g.floating_point_range and g.additional_constraints == "3 elements; non-zero; finite"
    rate = Param("rate_hz", 100.0, "", low=0.0, low_open=True).descriptor()  # one bound only
    assert not rate.floating_point_range and rate.additional_constraints == "in (0, inf]; finite"


def test_a_node_shows_the_range_and_refuses_with_its_own_reason():
    """rclpy checks a descriptor's range before the node's callback, in its own words; the
    node's rule still answers first, and a start-up value out of range stops it with our line."""
    import rclpy
    from rclpy.parameter import Parameter

    from handgrasp_ros.nodes.parameters import FATIGUE_FREE_FRACTION, ParameterSet

    ctx = rclpy.Context()
    rclpy.init(args=["--ros-args", "-p", "mu:=0.3"], context=ctx)
    try:
        node = rclpy.create_node("parameter_range_test", context=ctx)
        ps = ParameterSet(node, (MU, CONE_FACETS, FATIGUE_FREE_FRACTION))
        d = node.describe_parameter("mu")
        assert d.floating_point_range[0].to_value == 10.0 and d.type == Parameter.Type.DOUBLE.value
        assert node.describe_parameter("cone_facets").integer_range[0].from_value == 3
        for name, value, why in [("mu", 11.0, "parameter mu must be <= 10, got 11.0"),
                                 ("mu", float("nan"), "parameter mu must be finite, got nan"),
                                 ("cone_facets", 2, "parameter cone_facets must be >= 3, got 2"),
                                 ("fatigue_free_fraction", 0.0, "parameter fatigue_free_fraction must be > 0, got 0.0")]:
            r = node.set_parameters([Parameter(name, value=value)])[0]
            assert not r.successful and r.reason == why, (name, r.reason)
        assert ps["mu"] == 0.3 and ps["cone_facets"] == 8
        r = node.set_parameters([Parameter("mu", value=10.0)])[0]
        assert r.successful and ps["mu"] == 10.0
        r = node.set_parameters([Parameter("mu", value="high")])[0]  # a wrong type: rclpy's reason
        assert not r.successful and "type" in r.reason.lower() and ps["mu"] == 10.0
        node.destroy_node()
        node = rclpy.create_node("parameter_range_test2", context=ctx,
                                 parameter_overrides=[Parameter("cone_facets", value=2000)])
        with pytest.raises(ParameterError, match=r"^parameter cone_facets must be <= 1024, got 2000$"):
            ParameterSet(node, (CONE_FACETS,))
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
