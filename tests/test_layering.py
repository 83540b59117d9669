"""The layers: only ``nodes/`` imports rclpy; only ``nodes/``, ``ros/`` and ``tools/`` import ROS
message packages. Every ``import`` in the package is read (also those inside functions)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "handgrasp_ros"
#: ROS message / service / interface packages the suite uses (any ``*_msgs``, ``*_srvs``,
#: ``*_interfaces`` counts too).
ROS_MESSAGE_PACKAGES = {"sensor_msgs", "geometry_msgs", "std_msgs", "shape_msgs", "diagnostic_msgs",
                        "visualization_msgs", "rcl_interfaces", "builtin_interfaces", "std_srvs", "rosgraph_msgs",
                        "rosidl_runtime_py", "sensor_msgs_py"}


def _imports(path: Path) -> set[str]:
    """Top-level package names imported by a module (absolute imports)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


def _is_ros_message(name: str) -> bool:
    return name in ROS_MESSAGE_PACKAGES or name.endswith(("_msgs", "_srvs", "_interfaces"))


def _layer(path: Path) -> str:
    rel = path.relative_to(PACKAGE).parts
    return rel[0] if len(rel) > 1 else ""


def test_only_nodes_import_rclpy_and_only_nodes_ros_tools_import_messages():
    modules = sorted(PACKAGE.rglob("*.py"))
    assert len(modules) > 50
    rclpy_users, message_users = set(), set()
    for path in modules:
        names = _imports(path)
        rel = str(path.relative_to(PACKAGE))
        if "rclpy" in names:
            rclpy_users.add(rel)
        if any(_is_ros_message(n) for n in names):
            message_users.add(rel)
    # tools/ starts nodes and talks to them as a client (the demo's driver, the example recorder)
    assert {p for p in rclpy_users if _layer(PACKAGE / p) not in ("nodes", "tools")} == set()
    assert {p for p in message_users if _layer(PACKAGE / p) not in ("nodes", "ros", "tools")} == set()
    # ros/ converts messages: no rclpy (no node, executor, QoS or parameter machinery)
    assert {p for p in rclpy_users if _layer(PACKAGE / p) == "ros"} == set()
    # the check sees the imports it guards (a test that cannot fail would not)
    assert "nodes/grasp_node.py" in rclpy_users and "ros/contact_cloud.py" in message_users


#: What each layer may not import: tools -> nodes -> ros -> core, never back up.
ABOVE = {"": ("nodes", "ros", "tools"), "ros": ("nodes", "tools"), "nodes": ("tools",)}


def test_imports_point_down_only():
    """The core imports none of ros/, nodes/, tools/; ros/ none of nodes/, tools/; nodes/ not tools/."""
    up = []
    for path in sorted(PACKAGE.rglob("*.py")):
        layer = _layer(path)
        forbidden = tuple(f"handgrasp_ros.{p}" for p in ABOVE.get(layer if layer in ABOVE else "", ()))
        if layer == "tools":
            continue
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            mod = node.module if isinstance(node, ast.ImportFrom) and node.level == 0 else None
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else ([mod] if mod else [])
            for n in names:
                if n.startswith(forbidden):
                    up.append(f"{path.relative_to(PACKAGE)}: {n}")
    assert up == []


def test_nodes_holds_nodes_and_their_plumbing_only():
    """nodes/: the eight node modules (each with main()) and the plumbing only nodes use; message
    conversion is in ros/, programs in tools/."""
    nodes = {p.stem for p in (PACKAGE / "nodes").glob("*.py")} - {"__init__"}
    with_main = {n for n in nodes if "\ndef main(" in (PACKAGE / "nodes" / f"{n}.py").read_text()}
    assert with_main == {"cable_node", "kinematics_node", "contact_node", "grasp_node", "rerun_node",
                         "grasp_planner_node", "bag_recorder", "bag_player"}
    assert nodes - with_main == {"node_main", "stop_signal", "parameters", "object_params", "object_input", "qos",
                                 "input_queue", "bad_input"}
