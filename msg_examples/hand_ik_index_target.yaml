header:
  stamp: {sec: 1798183874, nanosec: 824670039}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
