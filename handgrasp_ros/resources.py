"""Where the package's data files are: the source tree or an installed share/ folder."""

from __future__ import annotations

from pathlib import Path

_SRC_ROOT = Path(__file__).resolve().parents[1]


def installed_versions(dists: tuple[str, ...]) -> dict[str, str]:
    """``{"python": ..., dist: version}`` of the installed distributions among ``dists``
    (those not installed are left out): for dataset cards and benchmark records."""
    import platform
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in dists:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    return out


def share_dir() -> Path:
    """The folder holding ``config/``, ``urdf/``, ``msg_examples/`` and ``data/``.

    In a source checkout that is the repository root; in a colcon install it is
    ``<prefix>/share/handgrasp_ros`` (found through the ament index when present).
    """
    if (_SRC_ROOT / "config" / "raptor_hand.yaml").is_file():
        return _SRC_ROOT
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("handgrasp_ros"))
    except Exception:  # noqa: BLE001 - ament index absent or package not indexed
        import sys

        return Path(sys.prefix) / "share" / "handgrasp_ros"


def default_hand_config() -> Path:
    return share_dir() / "config" / "raptor_hand.yaml"


def shared_config() -> Path:
    """The suite's one configuration, ``config/handgrasp.yaml`` (the params file of every node)."""
    return share_dir() / "config" / "handgrasp.yaml"


def node_parameters(node: str, path: Path | str | None = None) -> dict:
    """The values a node gets from a ROS params file (default :func:`shared_config`): the ``/**``
    section, then the node's own section over it (as rcl applies them). Keys the node does not
    declare are included (the node ignores them)."""
    import yaml

    doc = yaml.safe_load(Path(path or shared_config()).read_text()) or {}
    values: dict = {}
    for key in ("/**", node, "/" + node):
        values.update((doc.get(key) or {}).get("ros__parameters") or {})
    return values


def ycb_dir() -> Path:
    """The YCB objects the package ships (collision meshes and masses, CC BY 4.0: see data/ycb/LICENSE)."""
    return share_dir() / "data" / "ycb"
