"""sensor_msgs/JointState <-> numpy, and the checks every node applies to it."""

from __future__ import annotations

from typing import Sequence

import numpy as np
from sensor_msgs.msg import JointState


def make_joint_state(names: Sequence[str], positions: np.ndarray, stamp, frame_id: str = "") -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = [float(x) for x in positions]
    return msg
