# e-NABLE Raptor-style body-powered hand. SI units: metres, radians, kilograms.
# Palm frame (REP 103): x toward the fingertips, y toward the thumb side, z out of
# the back of the hand; the palmar side faces -z, so fingers flex toward -z.
# Each finger is a planar serial chain flexing about its own local +y axis,
# starting straight along its local +x axis (Hwang 2025's chain:
# seg_end = base + L (cos th, 0, -sin th) with cumulative angles).
name: raptor_hand

palm:
  size: [0.090, 0.080, 0.020]      # box x y z, m, centred on the palm frame origin
  mass: 0.120                      # kg

# Tendon cam of Hwang 2025: theta_mcp = fold_to_mcp * s, then each further joint
# turns cam_multipliers[k] times the joint before it (pip = 0.75 mcp, dip = 0.70 pip).
cable:
  wrist_lever_arm: 0.019           # m of cable excursion per rad of wrist flexion
  full_fold_excursion: 0.020       # m of cable pulled to reach fold s = 1
  wrist_angle_range: [-0.60, 1.40] # rad, physical wrist flexion range (extension < 0)

material_density: 1240.0           # kg/m^3 (PLA), for link inertials

fingers:
  thumb:
    # Opposes the fingers: hangs from the palmar side near the wrist, straight
    # down (-z) when open, and flexes toward +x, under the palm.
    base_xyz: [0.000, 0.035, -0.012]
    base_rpy: [0.0, 1.5707963267948966, 3.141592653589793]
    link_lengths: [0.040, 0.035]
    link_radii: [0.009, 0.008]
    joint_limits: [[0.0, 1.7453292519943295], [0.0, 1.7453292519943295]]
    fold_to_mcp: 1.5707963267948966
    cam_multipliers: [0.75]
  index:
    base_xyz: [0.045, 0.0285, 0.0]
    base_rpy: [0.0, 0.0, 0.0]
    link_lengths: [0.035, 0.025, 0.030]
    link_radii: [0.008, 0.0075, 0.007]
    joint_limits: [[0.0, 1.7453292519943295], [0.0, 1.7453292519943295], [0.0, 1.7453292519943295]]
    fold_to_mcp: 1.5707963267948966
    cam_multipliers: [0.75, 0.70]
  middle:
    base_xyz: [0.045, 0.0095, 0.0]
    base_rpy: [0.0, 0.0, 0.0]
    link_lengths: [0.035, 0.025, 0.030]
    link_radii: [0.008, 0.0075, 0.007]
    joint_limits: [[0.0, 1.7453292519943295], [0.0, 1.7453292519943295], [0.0, 1.7453292519943295]]
    fold_to_mcp: 1.5707963267948966
    cam_multipliers: [0.75, 0.70]
  ring:
    base_xyz: [0.045, -0.0095, 0.0]
    base_rpy: [0.0, 0.0, 0.0]
    link_lengths: [0.033, 0.025, 0.030]
    link_radii: [0.008, 0.0075, 0.007]
    joint_limits: [[0.0, 1.7453292519943295], [0.0, 1.7453292519943295], [0.0, 1.7453292519943295]]
    fold_to_mcp: 1.5707963267948966
    cam_multipliers: [0.75, 0.70]
  pinky:
    base_xyz: [0.045, -0.0285, 0.0]
    base_rpy: [0.0, 0.0, 0.0]
    link_lengths: [0.016, 0.0155, 0.030]
    link_radii: [0.007, 0.0065, 0.006]
    joint_limits: [[0.0, 1.7453292519943295], [0.0, 1.7453292519943295], [0.0, 1.7453292519943295]]
    fold_to_mcp: 1.5707963267948966
    cam_multipliers: [0.75, 0.70]
    # Optional per-link mesh (visual and collision), e.g.:
    # meshes:
    #   pinky_distal: {path: ../../shared/data/raptor_hand/RaptorFingerTipShort_2.11.stl, scale: 0.001,
    #                  xyz: [0, 0, 0], rpy: [0, 0, 0]}
    # Optional tendon (handgrasp_ros.hand.tendon): moment arms m and/or return-spring stiffness
    # N m/rad per joint; its free closing must be the cam above. Default: equal moment arms, the
    # full fold at cable_excursion and return_tension_N (top level, default 2 N), e.g.:
    # tendon: {moment_arms: [0.0056, 0.0056, 0.0056]}

# How a finger closes: coupled (one fold, the cam's fixed joint ratios above: Hwang 2025; the whole
# finger stops at its first contact) | tendon (the finger as printed: a tendon over every joint
# and return cords; the links beyond the first that touches keep curling: handgrasp_ros.contacts.wrapping).
finger_model: coupled

# How the wearer's one pull reaches the fingers (handgrasp_ros.grasp.transmission): a printed
# Raptor ties every finger's string to one tensioner block that the wrist pulls; modelled as a
# whippletree with equal shares (T_i = P / 5). `independent` (every tension free) is a lower bound.
transmission:
  kind: whippletree
