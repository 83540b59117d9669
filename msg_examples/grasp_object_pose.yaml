header:
  stamp: {sec: 0, nanosec: 0}
  frame_id: palm
pose:
  position: {x: 0.045, y: 0.0, z: -0.06}
  orientation: {x: 0.7071067811865475, y: 0.0, z: 0.0, w: 0.7071067811865476}
