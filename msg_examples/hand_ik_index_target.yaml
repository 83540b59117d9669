header:
  stamp: {sec: 1797179775, nanosec: 406874322}
  frame_id: palm
point: {x: 0.1, y: 0.0285, z: -0.03}
