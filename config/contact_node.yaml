contact_node:
  ros__parameters:
    hand_config: ""          # empty: the package's config/raptor_hand.yaml
    mode: any_link           # any_link | tip_first (Hwang 2025's rule: the fingertip link must touch first)
    s_max: 1.0               # largest fold searched for a first contact
    # The object (flat spec of handgrasp_ros.objects.load_object; SI units, palm frame).
    # Default: a cup-sized cylinder, axis along the palm y axis, under the palm in front of it,
    # so that the thumb and the fingers close on opposite sides. Write vectors as floats.
    shape: cylinder
    radius: 0.035            # m
    length: 0.10             # m
    mass: 0.0                # kg; 0 = density x volume
    density: 1000.0          # kg/m^3
    position: [0.065, 0.0, -0.052]           # m
    orientation_rpy: [1.5707963267948966, 0.0, 0.0]  # rad: object z (cylinder axis) -> palm y
