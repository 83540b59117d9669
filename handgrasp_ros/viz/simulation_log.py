"""A Rerun recording of one dynamic check (``handgrasp simulate --record``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from handgrasp_ros.viz.rerun_log import GraspRecorder


def record_simulation(kin, obj, sim, path: str | Path) -> int:
    """Write ``sim.frames`` (the hand's joints and the object's pose over simulated time) to
    ``path`` (.rrd), with the outcome as a text log at the end; returns the frames written."""
    with GraspRecorder(kin.config, save=path, time_kind="duration", kinematics=kin) as rec:
        rec.log_hand_meshes()
        for k, (t, pose, angles) in enumerate(sim.frames):
            if k == 0:
                rec.log_object(t, obj.with_pose(pose))
            rec.log_hand(t, np.asarray(angles, dtype=float))
            rec.log_object_pose(t, pose, centroid=obj.centroid)
        if sim.frames:
            rec.log_verdict(sim.frames[-1][0], "OK" if sim.held else "ERROR", sim.reason,
                            {"displacement_m": sim.displacement_m, "rotation_rad": sim.rotation_rad})
    return len(sim.frames)
