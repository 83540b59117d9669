header:
  stamp: {sec: 1797404647, nanosec: 816661835}
  frame_id: palm
status:
- level: 2
  name: 'handgrasp_ros: grasp'
  message: total cable tension 113.9 N exceeds the wearer's fatigue-free limit 40.0 N (20% of 200 N)
  hardware_id: cylinder
  values:
  - {key: holds, value: 'false'}
  - {key: reason_code, value: tension_over_limit}
  - {key: equilibrium, value: 'true'}
  - {key: force_closure, value: 'true'}
  - {key: force_closure_margin, value: '0.134888625'}
  - {key: epsilon, value: '0.0354308851'}
  - {key: contacts, value: '5'}
  - {key: cable_tension_N, value: '113.929745'}
  - {key: cable_tension_ratio, value: '2.84824363'}
  - {key: object, value: cylinder}
  - {key: mass_kg, value: '0.38422719'}
  - {key: solve_time_ms, value: '3.170902'}
  - {key: normal_force_thumb_N, value: '10.2001257'}
  - {key: normal_force_index_N, value: '8.63208951'}
  - {key: normal_force_middle_N, value: '0.162573447'}
  - {key: normal_force_ring_N, value: '1.40546271'}
  - {key: normal_force_pinky_N, value: '-8.88951229e-15'}
  - {key: cable_tension_thumb_N, value: '74.0940113'}
  - {key: cable_tension_index_N, value: '34.5338611'}
  - {key: cable_tension_middle_N, value: '0'}
  - {key: cable_tension_ring_N, value: '5.30187265'}
  - {key: cable_tension_pinky_N, value: '2.86514525e-09'}
