header:
  stamp: {sec: 1797404648, nanosec: 815428243}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
