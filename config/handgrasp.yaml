# The suite's one configuration: every node reads this file (--params-file, or the launch file).
# `/**:` holds what several nodes share (the hand, the object, gravity, friction, contact model);
# each node's own section holds only its own parameters. A node ignores shared keys it does not
# declare. The code defaults equal these values, so `ros2 run handgrasp_ros <node>` without a
# params file behaves as documented. SI units, palm frame (REP 103). Write vectors as floats.
# Changing the object at run time: set it on contact_node (`ros2 param set /contact_node ...`);
# grasp_node, rerun_node and grasp_planner_node follow it (object_source) and refuse a direct change.
/**:
  ros__parameters:
    hand_config: ""                      # empty: the package's config/raptor_hand.yaml
    # Analysis (grasp_node and grasp_planner_node: handgrasp_ros/settings.py; mu and cone_facets also draw
    # rerun_node's cones).
    gravity_direction: [0.0, -1.0, 0.0]  # palm frame: the hand held thumb up, the cup's axis vertical
    mu: 0.5                              # Coulomb friction coefficient
    contact_model: hard_finger           # frictionless | hard_finger | soft_finger
    cone_facets: 8                       # facets of the inscribed friction pyramid
    cone: pyramid                        # grasp_node, grasp_planner_node: pyramid (every "cannot hold" confirmed on the exact cone) | exact
    epsilon: auto                        # grasp_node, grasp_planner_node: auto (when force closure) | always | never
    mode: any_link                       # contact_node, grasp_planner_node: any_link | tip_first (Hwang 2025's rule: the fingertip link must touch first)
    wearer_max_cable_force_N: 200.0      # N (grasp_node, grasp_planner_node)
    fatigue_free_fraction: 0.2           # limit = 20% of the wearer's maximum
    stability: weak                      # grasp_node, grasp_planner_node: weak (some cone forces balance the load, every finger's tension free) | produced (the forces the hand produces at the wearer's one pull)
    transmission: hand                   # with produced: hand (the hand config's: whippletree) | whippletree | independent
    # The object (flat spec of handgrasp_ros.objects.load_object). Default: the demo's cup, a
    # 0.2 kg cylinder, axis along the palm y axis, under the palm in front of it, so that the
    # thumb and the fingers close on opposite sides; it holds with 32.0 N of cable tension,
    # under the 40 N fatigue-free limit (20 % of 200 N).
    shape: cylinder                      # box | sphere | cylinder | capsule | polyhedron | mesh | ycb | "" (none)
    size: [0.0, 0.0, 0.0]                # m, box (zeros: not given)
    radius: 0.035                        # m
    length: 0.10                         # m
    seed: -1                             # polyhedron seed (-1: not given)
    n_points: 12                         # polyhedron hull points
    scale: [0.03, 0.02, 0.02]            # m, polyhedron half-extents
    mesh_path: ""                        # mesh file or YCB folder
    mesh_scale: 1.0                      # mesh units -> m
    mass: 0.2                            # kg; 0 = density x volume
    density: 1000.0                      # kg/m^3
    position: [0.045, 0.0, -0.06]        # m, palm frame
    orientation_rpy: [1.5707963267948966, 0.0, 0.0]  # rad: object z (cylinder axis) -> palm y
    name: ""                             # empty: from the shape
    max_mesh_triangles: 20000            # largest /grasp/object mesh accepted (a larger one is refused, the old object stays)
    object_source: /contact_node         # grasp_node, rerun_node, grasp_planner_node: the node that owns the object

cable_node:
  ros__parameters:
    rate_hz: 100.0           # Hz, joint states without input
    profile: ""              # "", hold, ramp or sine ("" = follow /hand/wrist_angle and /hand/cable_excursion)
    profile_period: 4.0      # s
    profile_amplitude: 1.0   # fold reached, in [0, 1]
    initial_fold: 0.0        # read-only at run time

kinematics_node:
  ros__parameters:
    fabrik_tolerance: 0.0001     # m, tip distance that counts as reached
    fabrik_max_iterations: 30    # FABRIK iterations (forward + backward reach) per IK target

contact_node:
  ros__parameters:
    s_max: 1.0               # largest fold searched for a first contact, in (0, 1]

grasp_node:
  ros__parameters:
    marker_force_scale: 0.01         # m of arrow per N in /grasp/markers

grasp_planner_node:
  ros__parameters:
    # The object it plans is contact_node's (object_source); its pose is what is planned.
    budget: 250                      # grasp evaluations of the search
    top: 20                          # distinct candidates kept
    robust_top: 8                    # best candidates given a hold probability
    robust_samples: 25               # perturbed presentations per hold probability the ranking uses
    fresh_samples: 25                # independent perturbed presentations of each reported hold probability
    probability_floor: 0.9           # rank wearer: the hold probability a grasp needs to rank as robust
    push_out: true                   # perturbed presentations pushed out of the palm and thumb before judged
    sigma_position_m: 0.005          # m per axis, presentation noise
    sigma_rotation_rad: 0.05         # rad, orientation noise
    sigma_mu: 0.1                    # friction noise
    rank: wearer                     # wearer | tension | robust | epsilon
    plan_seed: 0                     # seed of the search's random draws
    plan_timeout_s: 0.0              # s of wall time, then the plan stops with the best so far (0: no limit)
    apply_best: false                # publish the best pose of a plan that holds on /grasp/object_pose
    plan_on_start: false             # read-only at run time: plan once at start-up (else on ~/plan)

rerun_node:
  ros__parameters:
    save: ""                 # .rrd file to write; empty: stream (connect) or serve a web viewer
    rrd_footer: false        # true: chunk manifest at the end of the .rrd (held in memory until exit: grows)
    connect: ""              # URL of a running Rerun viewer / proxy
    grpc_port: 9876          # served viewer (0: a free port)
    web_port: 9090
    log_rate_hz: 30.0        # messages logged per second and stream at most (the newest of a burst kept)

bag_recorder:
  ros__parameters:
    output: ""               # empty: bags/handgrasp_<date>_<time>
    storage: mcap            # mcap | sqlite3
    chunk_kib: 64
    flush_interval: 0.5      # s
    discovery_period: 0.5    # s
    # topics: every topic of the suite (handgrasp_ros.topics.TOPIC_TYPES); types: discovered

bag_player:
  ros__parameters:
    bag: ""                  # required: the bag folder (or .mcap / .db3 file) to play
    rate: 1.0                # speed factor (<= 0 or >= 1000: as fast as possible)
    loop: false
    clock: false
    wait_for_subscribers: 1  # per played topic; after discovery_time only topics someone subscribes to
    wait_timeout: 10.0       # s
    discovery_time: 3.0      # s: under load a fresh process may not see a subscriber within 1 s
    exit_when_done: true
    validate: true
