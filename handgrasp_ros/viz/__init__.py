"""Rerun visualisation (core: no rclpy): :class:`GraspRecorder` logs, :func:`read_rrd` reads back.

Entity paths and units: see :mod:`handgrasp_ros.viz.rerun_log`.
"""

from handgrasp_ros.viz.rerun_log import (
    FORCE_SCALE_M_PER_N,
    GraspRecorder,
    Nanos,
    link_mesh,
    start_local_server,
    time_ns,
)
from handgrasp_ros.viz.rrd_reader import entity_paths, read_rrd, rows, text_rows

__all__ = [
    "FORCE_SCALE_M_PER_N",
    "GraspRecorder",
    "Nanos",
    "entity_paths",
    "link_mesh",
    "read_rrd",
    "rows",
    "start_local_server",
    "text_rows",
    "time_ns",
]
