header:
  stamp: {sec: 1797406104, nanosec: 652545233}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
