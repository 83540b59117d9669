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


#: The libraries the physics is computed with (solvers, rigid-body dynamics, collision, meshes):
#: nodes/ and ros/ reach them only through the core.
PHYSICS_LIBRARIES = {"scipy", "pinocchio", "coal", "hppfcl", "fcl", "trimesh", "osqp", "clarabel"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    """``handgrasp_ros.a.b`` names a module: a .py file, a package, or a compiled extension
    (its C source ``b.c``, built by setup.py)."""
    p = PACKAGE.parent.joinpath(*name.split("."))
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file() or p.with_suffix(".c").is_file()


def _edges(path: Path) -> dict[str, int]:
    """The package's modules imported by one module (every import: inside functions and under
    ``TYPE_CHECKING`` too; relative ones resolved), each with its first line number. ``from
    pkg import name`` imports the module ``pkg.name`` when there is one, else ``pkg``."""
    me = _module_name(path)
    base = me.split(".") if path.name == "__init__.py" else me.split(".")[:-1]
    out: dict[str, int] = {}
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:
                mod = ".".join(base[: len(base) - node.level + 1] + ([mod] if mod else []))
            targets = [f"{mod}.{a.name}" if _is_module(f"{mod}.{a.name}") else mod for a in node.names]
        else:
            continue
        for t in targets:
            if t.split(".")[0] != PACKAGE.name:
                continue
            while not _is_module(t):  # from handgrasp_ros.grasp.analysis import X -> that module
                t = t.rpartition(".")[0]
            if t != me:
                out.setdefault(t, node.lineno)
    return out


def _circles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _describe(graph: dict[str, dict[str, int]], circles: list[list[str]]) -> list[str]:
    return [f"{a}:{line} -> {b}" for comp in circles for a in comp for b, line in graph[a].items() if b in comp]


def _module_graph() -> dict[str, dict[str, int]]:
    return {_module_name(p): _edges(p) for p in sorted(PACKAGE.rglob("*.py"))}


def test_no_import_circle_among_modules():
    """No module of the package imports, directly or through others, one that imports it back
    (an import inside a function or under TYPE_CHECKING counts: it is still a dependency)."""
    graph = _module_graph()
    # the graph holds the imports it guards: top-level, in a function, a compiled extension
    assert "handgrasp_ros.grasp.finger_wrenches" in graph["handgrasp_ros.grasp.analysis"]
    assert "handgrasp_ros.study.report" in graph["handgrasp_ros.study.run"]
    assert "handgrasp_ros.grasp._nnls" in graph["handgrasp_ros.grasp.nnls"]
    assert _circles({"a": {"b": 1}, "b": {"c": 1}, "c": {"a": 1}, "d": {"a": 1}}) == [["a", "b", "c"]]
    assert _describe(graph, _circles(graph)) == []


def _unit(module: str) -> str:
    """A module's unit of layering: its subpackage (``grasp``, ``nodes``) or, at the top, itself."""
    return module.split(".")[1] if module.count(".") >= 1 else module


def test_no_import_circle_among_subpackages():
    """The subpackages and the top-level modules are layers too: ``hand`` below ``kinematics``
    below ``contacts`` ..., so no arrow points back up from one to another."""
    units: dict[str, dict[str, int]] = {}
    for a, targets in _module_graph().items():
        for b, line in targets.items():
            if _unit(a) != _unit(b):
                units.setdefault(_unit(a), {}).setdefault(_unit(b), line)
    assert "hand" in units["kinematics"] and "grasp" in units["planning"]
    assert _circles(units) == []


def test_nodes_and_ros_compute_no_physics():
    """nodes/ and ros/ do no physics (docs/design.md, Layers): neither imports a solver, the
    rigid-body, collision or mesh libraries; they call the core, which does."""
    users = sorted(str(p.relative_to(PACKAGE)) for layer in ("nodes", "ros") for p in (PACKAGE / layer).rglob("*.py")
                   if _imports(p) & PHYSICS_LIBRARIES)
    assert users == []
    assert _imports(PACKAGE / "grasp" / "cable_tension.py") & PHYSICS_LIBRARIES  # the check sees them
