header:
  stamp: {sec: 1797195164, nanosec: 992010593}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
