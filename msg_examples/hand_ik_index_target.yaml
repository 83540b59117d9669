header:
  stamp: {sec: 1798204709, nanosec: 314971247}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
