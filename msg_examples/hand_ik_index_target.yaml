header:
  stamp: {sec: 1797421847, nanosec: 392596293}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
