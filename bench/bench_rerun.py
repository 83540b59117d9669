"""Rerun logging cost per frame and recording size (GraspRecorder, handgrasp_ros.viz).

* ``hand_frame``: one 100 Hz joint-state frame: 15 link transforms (FK), fingertips, the
  per-finger folds and the commanded fold / cable tension scalars.
* ``grasp_frame``: a hand frame plus 5 contacts with normals, friction cones (8 facets),
  forces, net force, normal-force scalars and the verdict text.
* Hand frames are buffered and sent as columns every ``batch_frames`` (25, as rerun_node):
  the median frame only buffers; ``*_mean`` includes the sends.
* ``bytes_per_s_100hz``: size of an .rrd of 10 s of hand frames at 100 Hz, per second
  (static meshes excluded: they are measured apart as ``static_bytes``).

``python bench/bench_rerun.py`` prints the figures (medians over the frames).
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from handgrasp_ros.contacts.contact import Contact
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.viz import GraspRecorder, Nanos

RATE_HZ = 100
SECONDS = 10
BATCH = 25


def _contacts() -> tuple[list[Contact], np.ndarray]:
    rng = np.random.default_rng(3)
    cs, fs = [], []
    for finger in ("thumb", "index", "middle", "ring", "pinky"):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        cs.append(Contact(point=rng.uniform(-0.05, 0.05, 3), normal=n, finger=finger, link=f"{finger}_distal"))
        fs.append(2.0 * n + 0.3 * rng.normal(size=3))
    return cs, np.array(fs)


def run() -> dict:
    kin = HandKinematics()
    n = RATE_HZ * SECONDS
    folds = 0.5 * (1 - np.cos(np.linspace(0, 4 * np.pi, n)))
    angles = [kin.angles_from_folds(s) for s in folds]
    t0 = 1_700_000_000_000_000_000
    dt = 1_000_000_000 // RATE_HZ
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        static_path = Path(tmp) / "static.rrd"
        with GraspRecorder(kin.config, save=static_path, kinematics=kin):
            pass
        out["static_bytes"] = static_path.stat().st_size

        path = Path(tmp) / "hand.rrd"
        hand_us = []
        with GraspRecorder(kin.config, save=path, kinematics=kin, batch_frames=BATCH) as rec:
            for i, a in enumerate(angles):
                t = Nanos(t0 + i * dt)
                s = time.perf_counter()
                rec.log_hand(t, a)
                rec.log_scalars(t, fold=float(folds[i]), cable_tension=10.0 * float(folds[i]))
                hand_us.append((time.perf_counter() - s) * 1e6)
        size = path.stat().st_size
        out["hand_frame_us_median"] = statistics.median(hand_us)
        out["hand_frame_us_mean"] = statistics.fmean(hand_us)  # includes the batched sends
        out["hand_frame_us_p90"] = float(np.percentile(hand_us, 90))
        out["bytes_per_s_100hz"] = (size - out["static_bytes"]) / SECONDS
        out["bytes_per_frame"] = (size - out["static_bytes"]) / n

        contacts, forces = _contacts()
        path2 = Path(tmp) / "grasp.rrd"
        grasp_us = []
        m = 300
        with GraspRecorder(kin.config, save=path2, kinematics=kin, batch_frames=BATCH) as rec:
            for i in range(m):
                t = Nanos(t0 + i * dt)
                s = time.perf_counter()
                rec.log_hand(t, angles[i])
                rec.log_scalars(t, fold=float(folds[i]), cable_tension=12.0)
                rec.log_grasp(t, contacts, forces=forces, mu=0.5, cone_facets=8)
                rec.log_verdict(t, "OK", "holds; force closure with 5 contacts", {"contacts": 5, "epsilon": 0.05})
                grasp_us.append((time.perf_counter() - s) * 1e6)
        out["grasp_frame_us_median"] = statistics.median(grasp_us)
        out["grasp_frame_us_mean"] = statistics.fmean(grasp_us)
        out["grasp_frame_us_p90"] = float(np.percentile(grasp_us, 90))
        out["grasp_bytes_per_s_100hz"] = (path2.stat().st_size - out["static_bytes"]) / (m / RATE_HZ)
    return out


if __name__ == "__main__":
    r = run()
    print(json.dumps({k: (round(v, 1) if isinstance(v, float) else v) for k, v in r.items()}, indent=2))
