# The demo (make demo): objects closed in turn, under one gravity direction.
# Every object is a flat spec of handgrasp_ros.objects.load_object (SI units, palm frame);
# entries with `ycb: true` are YCB objects shipped in data/ycb/ (CC BY 4.0, see its LICENSE);
# their mesh_path is relative to that folder (skipped, with the reason, if it is absent).
# An object without `position` is planned (handgrasp_ros.planning: least cable tension that
# holds, with its hold probability); the box keeps a fixed pose (tests/test_grasp_tension.py uses it).
gravity_direction: [0.0, -1.0, 0.0]   # the hand held thumb up (a cup's axis vertical)
mu: 0.5
wearer_max_cable_force_N: 200.0
fatigue_free_fraction: 0.2
ramp_seconds: 2.0                     # wrist flexion from open to a full fold
hold_seconds: 0.4
objects:
  - {name: cup, shape: cylinder, radius: 0.035, length: 0.10, mass: 0.2}
  - {name: box, shape: box, size: [0.05, 0.09, 0.05], density: 1000.0, position: [0.04, 0.0, -0.035]}
  - {name: polyhedron_7, shape: polyhedron, seed: 7, scale: [0.03, 0.045, 0.03]}
  - {name: polyhedron_11, shape: polyhedron, seed: 11, scale: [0.03, 0.045, 0.03]}
  - {name: polyhedron_3, shape: polyhedron, seed: 3, scale: [0.03, 0.045, 0.03]}
  - {name: tennis_ball, shape: ycb, ycb: true, mesh_path: YcbTennisBall}
  - {name: soup_can, shape: ycb, ycb: true, mesh_path: YcbTomatoSoupCan}
