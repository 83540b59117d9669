"""Hand description loading and validation."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from handgrasp_ros.exceptions import ConfigError
from handgrasp_ros.hand.config import FINGER_NAMES, load_hand_config, parse_hand_config


@pytest.fixture
def raw(repo):
    return yaml.safe_load((repo / "config" / "raptor_hand.yaml").read_text())


def test_default_config_has_hwang2025s_dimensions(hand_config):
    assert hand_config.finger_names == FINGER_NAMES
    assert hand_config.finger("index").link_lengths == (0.035, 0.025, 0.030)
    assert hand_config.finger("middle").link_lengths == (0.035, 0.025, 0.030)
    assert hand_config.finger("ring").link_lengths == (0.033, 0.025, 0.030)
    assert hand_config.finger("pinky").link_lengths == (0.016, 0.0155, 0.030)
    assert hand_config.finger("thumb").n_joints == 2
    assert len(hand_config.joint_names) == 14
    np.testing.assert_allclose(hand_config.finger("index").joint_per_fold, [np.pi / 2, 0.75 * np.pi / 2, 0.7 * 0.75 * np.pi / 2])


def test_default_load_without_path_finds_package_config():
    assert load_hand_config().finger("ring").link_lengths[0] == 0.033


def _expect(raw, match):
    with pytest.raises(ConfigError, match=match):
        parse_hand_config(raw)


def test_missing_field_is_named(raw):
    del raw["fingers"]["index"]["link_lengths"]
    _expect(raw, r"missing field 'fingers\.index\.link_lengths'")


def test_missing_top_level_section(raw):
    del raw["cable"]
    _expect(raw, r"missing field 'cable'")


def test_negative_length_is_named(raw):
    raw["fingers"]["ring"]["link_lengths"][1] = -0.02
    _expect(raw, r"'fingers\.ring\.link_lengths\[1\]' must be positive")


def test_limits_out_of_order(raw):
    raw["fingers"]["middle"]["joint_limits"][2] = [1.0, 0.5]
    _expect(raw, r"'fingers\.middle\.joint_limits\[2\]' is out of order")


def test_unknown_finger_name(raw):
    raw["fingers"]["sixth"] = copy.deepcopy(raw["fingers"]["index"])
    _expect(raw, r"unknown finger name 'fingers\.sixth'")


def test_wrong_link_count_for_thumb(raw):
    raw["fingers"]["thumb"]["link_lengths"] = [0.04, 0.03, 0.02]
    _expect(raw, r"'fingers\.thumb\.link_lengths' must list 2 lengths")


def test_nan_is_rejected(raw):
    raw["palm"]["size"][0] = float("nan")
    _expect(raw, r"'palm\.size\[0\]' must be a finite number")


def test_cam_range_must_fit_limits(raw):
    raw["fingers"]["index"]["joint_limits"][0] = [0.0, 1.0]  # MCP reaches pi/2 at s = 1
    _expect(raw, r"'fingers\.index\.joint_limits\[0\]'.*cam range")


def test_unknown_mesh_link(raw):
    raw["fingers"]["pinky"]["meshes"] = {"pinky_knuckle": {"path": "x.stl"}}
    _expect(raw, r"'fingers\.pinky\.meshes\.pinky_knuckle' names no link")


def test_unreadable_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read hand config"):
        load_hand_config(tmp_path / "nope.yaml")


def test_bad_yaml(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("palm: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_hand_config(p)
