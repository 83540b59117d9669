"""The suite's launch description (``launch/handgrasp.launch.xml``) read without the ROS launch packages.

The demo starts its node processes from this file, so the suite's list of nodes, their params
files and their arguments are written once, for ``ros2 launch`` and for the demo. Only the
subset of the ROS 2 XML launch format the file uses is understood: ``<arg name default>``,
``<node pkg exec name if unless>`` with ``<param from>`` and ``<param name value>``, and the
substitutions ``$(var NAME)`` and ``$(find-pkg-share handgrasp_ros)``; anything else raises
:class:`LaunchFileError` (so the file cannot silently grow what the demo would ignore).
A parameter value is read as YAML, as launch_ros does (``'true'`` -> True, ``''`` -> "").
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from handgrasp_ros.exceptions import ConfigError
from handgrasp_ros.resources import share_dir

PACKAGE = "handgrasp_ros"
_SUBST = re.compile(r"\$\(([a-z-]+)\s+([^)]*)\)")


class LaunchFileError(ConfigError):
    """The launch file uses something this reader does not understand, or an argument is unknown."""


@dataclass(frozen=True)
class LaunchNode:
    """One ``<node>`` of the launch file, with substitutions applied.

    Attributes:
        pkg, exec, name: as in the file (``exec`` is a console script of the package).
        params_files: ``<param from=...>`` paths in order (later ones win).
        params: ``<param name value>`` values (applied after the files).
    """

    pkg: str
    exec: str
    name: str
    params_files: tuple[Path, ...] = ()
    params: Mapping[str, Any] = field(default_factory=dict)

    @property
    def module(self) -> str:
        """The Python module of the executable (``python -m <module>`` runs it as the console script does)."""
        return f"{PACKAGE}.nodes.{self.exec}"

    def ros_args(self, extra: Mapping[str, Any] | None = None) -> list[str]:
        """``--ros-args`` of this node: its params files, then its params, then ``extra``.

        The params are given as ``-p <node>:<name>:=<value>`` after the files: rcl lets a node's
        own section of a params file win over a plain ``-p name:=value``, not over this."""
        args = ["--ros-args", "-r", f"__node:={self.name}"]
        for f in self.params_files:
            args += ["--params-file", str(f)]
        for k, v in {**self.params, **(extra or {})}.items():
            args += ["-p", f"{self.name}:{k}:={param_text(v)}"]
        return args


def param_text(v: Any) -> str:
    """A value as ``-p name:=<text>`` needs it (YAML: lists of floats, true/false, '' for empty)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(param_text(x) for x in v) + "]"
    if isinstance(v, str):
        return v if v else "''"
    return repr(v)


def default_launch_file() -> Path:
    return share_dir() / "launch" / "handgrasp.launch.xml"


def _substitute(text: str, args: Mapping[str, str], used: set[str]) -> str:
    def repl(m: re.Match) -> str:
        kind, value = m.group(1), m.group(2).strip()
        if kind == "var":
            if value not in args:
                raise LaunchFileError(f"$(var {value}): no <arg name='{value}'>")
            used.add(value)
            return args[value]
        if kind == "find-pkg-share":
            if value != PACKAGE:
                raise LaunchFileError(f"$(find-pkg-share {value}): only {PACKAGE} is known here")
            return str(share_dir())
        raise LaunchFileError(f"unsupported substitution $({kind} ...)")

    return _SUBST.sub(repl, text)


def _truth(text: str, where: str) -> bool:
    t = text.strip().lower()
    if t in ("true", "1"):
        return True
    if t in ("false", "0"):
        return False
    raise LaunchFileError(f"{where}: condition must be true or false, got {text!r}")


@dataclass(frozen=True)
class LaunchDescription:
    """The arguments (name -> default) and every node of the file (conditions not yet applied)."""

    path: Path
    arguments: Mapping[str, str]
    root: ET.Element

    def nodes(self, arguments: Mapping[str, str] | None = None, *, used: set[str] | None = None) -> list[LaunchNode]:
        """The nodes that start with these argument values (``if`` / ``unless`` applied).

        ``used``: filled with the names of the arguments the file refers to."""
        unknown = set(arguments or {}) - set(self.arguments)
        if unknown:
            raise LaunchFileError(f"unknown launch arguments {sorted(unknown)} (known: {sorted(self.arguments)})")
        used = set() if used is None else used
        defaults = {k: _substitute(v, {}, set()) for k, v in self.arguments.items()}
        values = {**defaults, **{k: str(v) for k, v in (arguments or {}).items()}}
        out: list[LaunchNode] = []
        for el in self.root:
            if el.tag == "arg":
                continue
            if el.tag != "node":
                raise LaunchFileError(f"unsupported launch element <{el.tag}>")
            a = {k: _substitute(v, values, used) for k, v in el.attrib.items()}
            extra = set(a) - {"pkg", "exec", "name", "output", "if", "unless"}
            if extra:
                raise LaunchFileError(f"<node exec={a.get('exec')!r}>: unsupported attributes {sorted(extra)}")
            start = True
            if "if" in a:
                start = _truth(a["if"], f"node {a['exec']} if")
            if "unless" in a:
                start = start and not _truth(a["unless"], f"node {a['exec']} unless")
            files: list[Path] = []
            params: dict[str, Any] = {}
            for p in el:
                if p.tag != "param":
                    raise LaunchFileError(f"<node exec={a['exec']!r}>: unsupported element <{p.tag}>")
                pa = {k: _substitute(v, values, used) for k, v in p.attrib.items()}
                if set(pa) == {"from"}:
                    files.append(Path(pa["from"]))
                elif set(pa) == {"name", "value"}:
                    params[pa["name"]] = yaml.safe_load(pa["value"])
                else:
                    raise LaunchFileError(f"<param> of {a['exec']}: use from=... or name=... value=...")
            if start:
                out.append(LaunchNode(a["pkg"], a["exec"], a.get("name", a["exec"]), tuple(files), params))
        return out


def read_launch_file(path: Path | str | None = None) -> LaunchDescription:
    """Parse the launch file (default: the package's ``launch/handgrasp.launch.xml``)."""
    path = Path(path) if path is not None else default_launch_file()
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise LaunchFileError(f"cannot read launch file {path}: {e}") from None
    if root.tag != "launch":
        raise LaunchFileError(f"{path}: the root element is <{root.tag}>, not <launch>")
    arguments: dict[str, str] = {}
    for el in root.findall("arg"):
        if "name" not in el.attrib:
            raise LaunchFileError(f"{path}: <arg> without a name")
        arguments[el.attrib["name"]] = el.attrib.get("default", "")
    return LaunchDescription(path, arguments, root)
