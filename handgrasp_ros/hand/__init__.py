"""The hand: its description (YAML), the generated URDF and the cable model."""

from handgrasp_ros.hand.config import (
    FINGER_NAMES,
    FingerConfig,
    HandConfig,
    LinkMesh,
    load_hand_config,
)

__all__ = ["FINGER_NAMES", "FingerConfig", "HandConfig", "LinkMesh", "load_hand_config"]
