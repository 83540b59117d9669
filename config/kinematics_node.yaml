kinematics_node:
  ros__parameters:
    hand_config: ""              # empty: the package's config/raptor_hand.yaml
    fabrik_tolerance: 0.0001     # m, tip distance that counts as reached
    fabrik_max_iterations: 30    # FABRIK iterations (forward + backward reach) per IK target
