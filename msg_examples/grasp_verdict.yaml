header:
  stamp: {sec: 1798204708, nanosec: 314807058}
  frame_id: palm
status:
- level: 0
  name: 'handgrasp_ros: grasp'
  message: holds; force closure with 5 contacts (thumb_distal, index_distal, middle_distal, ring_distal, pinky_distal)
  hardware_id: cylinder
  values:
  - {key: holds, value: 'true'}
  - {key: reason_code, value: ok}
  - {key: cone_decided, value: pyramid}
  - {key: solver, value: nnls}
  - {key: pyramid_reason_code, value: ok}
  - {key: equilibrium, value: 'true'}
  - {key: force_closure, value: 'true'}
  - {key: force_closure_margin, value: '0.190005885'}
  - {key: epsilon, value: '0.0384811568'}
  - {key: contacts, value: '5'}
  - {key: cable_tension_N, value: '32.0051728'}
  - {key: required_cable_tension_N, value: '32.0051728'}
  - {key: cable_tension_ratio, value: '0.800129321'}
  - {key: stability, value: weak}
  - {key: object, value: cylinder}
  - {key: mass_kg, value: '0.2'}
  - {key: object_revision, value: '0'}
  - {key: object_id, value: b6980e5dcc48d50e}
  - {key: solve_time_ms, value: '5.861396'}
  - {key: normal_force_thumb_N, value: '2.71654134'}
  - {key: normal_force_index_N, value: '2.65020596'}
  - {key: normal_force_middle_N, value: '0'}
  - {key: normal_force_ring_N, value: '0'}
  - {key: normal_force_pinky_N, value: '0.0815459158'}
  - {key: cable_tension_thumb_N, value: '12.6616704'}
  - {key: cable_tension_index_N, value: '18.7232954'}
  - {key: cable_tension_middle_N, value: '0'}
  - {key: cable_tension_ring_N, value: '0'}
  - {key: cable_tension_pinky_N, value: '0.620207056'}
