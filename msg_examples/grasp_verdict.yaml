header:
  stamp: {sec: 1797406103, nanosec: 648866560}
  frame_id: palm
status:
- level: 0
  name: 'handgrasp_ros: grasp'
  message: holds; force closure with 5 contacts (thumb_distal, index_distal, middle_distal, ring_distal, pinky_distal)
  hardware_id: cylinder
  values:
  - {key: holds, value: 'true'}
  - {key: reason_code, value: ok}
  - {key: equilibrium, value: 'true'}
  - {key: force_closure, value: 'true'}
  - {key: force_closure_margin, value: '0.200764092'}
  - {key: epsilon, value: '0.0416047635'}
  - {key: contacts, value: '5'}
  - {key: cable_tension_N, value: '32.6452494'}
  - {key: required_cable_tension_N, value: '32.6452494'}
  - {key: cable_tension_ratio, value: '0.816131235'}
  - {key: object, value: cylinder}
  - {key: mass_kg, value: '0.2'}
  - {key: solve_time_ms, value: '3.738068'}
  - {key: normal_force_thumb_N, value: '2.77035136'}
  - {key: normal_force_index_N, value: '2.69059847'}
  - {key: normal_force_middle_N, value: '1.70798733e-15'}
  - {key: normal_force_ring_N, value: '-1.90532451e-15'}
  - {key: normal_force_pinky_N, value: '0.0948539882'}
  - {key: cable_tension_thumb_N, value: '13.4797728'}
  - {key: cable_tension_index_N, value: '18.4480621'}
  - {key: cable_tension_middle_N, value: '0'}
  - {key: cable_tension_ring_N, value: '0'}
  - {key: cable_tension_pinky_N, value: '0.717414505'}
