"""The dynamic check: the suite's own hand and object in MuJoCo (the suite's second opinion).

:func:`simulate_grasp` closes the simulated hand on an object held at a pose, pulls the cables,
releases the object and says whether it stays (:mod:`~handgrasp_ros.simulation.protocol`);
:func:`build_model` writes the MuJoCo model from the same hand description, URDF and object
(:mod:`~handgrasp_ros.simulation.mjcf`). Core: no rclpy.
"""

from handgrasp_ros.simulation.mjcf import SimOptions, build_model
from handgrasp_ros.simulation.protocol import SimulationResult, simulate_grasp

__all__ = ["SimOptions", "SimulationResult", "build_model", "simulate_grasp"]
