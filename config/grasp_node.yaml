grasp_node:
  ros__parameters:
    hand_config: ""                  # empty: the package's config/raptor_hand.yaml
    mu: 0.5                          # Coulomb friction coefficient
    contact_model: hard_finger       # frictionless | hard_finger | soft_finger
    cone_facets: 8                   # facets of the inscribed friction pyramid
    gravity_direction: [0.0, -1.0, 0.0]  # palm frame: the hand held thumb up, a cup's axis vertical
    epsilon: auto                    # auto (when force closure) | always | never
    wearer_max_cable_force_N: 200.0  # N
    fatigue_free_fraction: 0.2       # limit = 20% of the wearer's maximum
    marker_force_scale: 0.01         # m of arrow per N in /grasp/markers
    # The object: the same parameters as contact_node (see config/contact_node.yaml).
    shape: cylinder
    radius: 0.035
    length: 0.10
    mass: 0.0
    density: 1000.0
    position: [0.065, 0.0, -0.052]
    orientation_rpy: [1.5707963267948966, 0.0, 0.0]
