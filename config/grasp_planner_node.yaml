grasp_planner_node:
  ros__parameters:
    hand_config: ""                  # empty: the package's config/raptor_hand.yaml
    mu: 0.5                          # Coulomb friction coefficient
    contact_model: hard_finger       # frictionless | hard_finger | soft_finger
    cone_facets: 8                   # facets of the inscribed friction pyramid
    gravity_direction: [0.0, -1.0, 0.0]  # palm frame: the hand held thumb up
    mode: any_link                   # first-contact rule: any_link | tip_first
    wearer_max_cable_force_N: 200.0  # N
    fatigue_free_fraction: 0.2       # limit = 20% of the wearer's maximum
    budget: 250                      # grasp evaluations of the search
    top: 20                          # distinct candidates kept
    robust_top: 5                    # candidates given a hold probability
    robust_samples: 25               # perturbed presentations per hold probability
    sigma_position_m: 0.005          # presentation noise, m per axis
    sigma_rotation_rad: 0.05         # orientation noise, rad
    sigma_mu: 0.1                    # friction noise
    rank: tension                    # tension | robust | epsilon
    plan_seed: 0                     # seed of the search's random draws
    apply_best: false                # publish the best pose on /grasp/object_pose
    plan_on_start: false             # plan once at start-up (else on ~/plan)
    # The object (its pose is ignored: it is what is planned); see config/contact_node.yaml.
    shape: cylinder
    radius: 0.035
    length: 0.10
    mass: 0.2
    density: 1000.0
