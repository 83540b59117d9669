header:
  stamp: {sec: 1798185171, nanosec: 754245129}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
