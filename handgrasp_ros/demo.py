"""The main job (``make demo``): run the node suite on default objects and report.

For now (issue 2) it generates the URDF and streams a cable ramp through a real
``cable_node`` process, printing the fold and fingertip heights it receives.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.hand.urdf import generate_urdf

OUT = Path("out")


def main() -> int:
    import rclpy
    from std_msgs.msg import Float64

    config = load_hand_config()
    OUT.mkdir(exist_ok=True)
    (OUT / "raptor_hand.urdf").write_text(generate_urdf(config))
    print(f"URDF written to {OUT / 'raptor_hand.urdf'}")
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "handgrasp_ros.nodes.cable_node", "--ros-args", "-p", "profile:=ramp", "-p", "profile_period:=2.0"],
        env=env,
    )
    rclpy.init()
    node = rclpy.create_node("demo_listener")
    folds: list[float] = []
    node.create_subscription(Float64, "/hand/fold", lambda m: folds.append(m.data), 100)
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < 4.0:
            rclpy.spin_once(node, timeout_sec=0.05)
            if proc.poll() is not None:
                print(f"error: cable_node exited with {proc.returncode}", file=sys.stderr)
                return 1
            if folds:
                print(f"\rfold s = {folds[-1]:.3f}  ({len(folds)} messages)", end="", flush=True)
    finally:
        proc.terminate()
        proc.wait(5)
        node.destroy_node()
        rclpy.try_shutdown()
    print()
    if not folds:
        print("error: no /hand/fold message received from cable_node", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
