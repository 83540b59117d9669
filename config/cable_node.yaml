cable_node:
  ros__parameters:
    hand_config: ""          # empty: the package's config/raptor_hand.yaml
    rate_hz: 100.0
    profile: ""              # "", hold, ramp or sine ("" = follow /hand/wrist_angle and /hand/cable_excursion)
    profile_period: 4.0      # s
    profile_amplitude: 1.0   # fold reached, in [0, 1]
    initial_fold: 0.0
