header:
  stamp: {sec: 1797409488, nanosec: 849999228}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
