# Placement planner settings (placing_planner.planner.load_planner_config). Every key is optional:
# a missing one keeps the default written here; an unknown one is refused. Units in brackets.
planner:
  method: mcts                   # mcts | random | grid (the baselines are for benchmarks)
  motion_fraction: 0.3           # share of a request's time budget kept for motion planning [1]
  max_motion_time: 5.0           # at most this much of it [s]
  max_motion_attempts: 3         # ranked placements tried for a motion [1]
  candidate_separation: 0.02     # candidates on one region are further apart than this [m]
  default_mass: 1.0              # mass of a box given only by its size [kg]
  rollout_budget: 0              # 0: deadline mode (anytime); N > 0: the search checks N
                                 # placements whatever the clock says (deterministic per seed)
  deterministic_ik_time: 1.0     # IK time limit in rollout mode, so only iterations bind [s]
  catalog: ''                    # objects file; '' = this package's config/objects.yaml

  robot:
    # Paths below example-robot-data's robots folder (or absolute).
    urdf: panda_description/urdf/panda.urdf
    srdf: panda_description/srdf/panda.srdf   # '' = no SRDF (neighbouring links only skipped)
    tool_frame: panda_hand_tcp
    arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
                 panda_joint6, panda_joint7]
    locked_joints: {panda_finger_joint1: 0.04, panda_finger_joint2: 0.04}   # fingers open [m]
    limit_margin: 0.02           # kept clear of the URDF position limits [rad]
    # Tool looking straight down at (0, 0, 0.75) m in the default cell [rad].
    preplace_configuration: [0.0, -0.0416, 0.0, -1.8030, 0.0, 1.7614, 0.7854]
    hand_links: [panda_hand]     # a grasped object must not overlap these
    gripper_links: [panda_hand, panda_leftfinger, panda_rightfinger]   # may touch the object

  ik:                            # damped least squares
    time_limit: 0.005            # per call [s]
    max_iterations: 30           # per start [1]
    restarts: 1                  # random restarts after a stall [1]
    position_tolerance: 1.0e-4   # [m]
    orientation_tolerance: 1.0e-3   # [rad]
    damping: 1.0e-4              # lambda^2 [1]
    max_step: 0.3                # per iteration [rad]
    stall_iterations: 8          # iterations without 1 % progress before giving up a start

  collision:
    min_obstacle_size: 0.001     # thinner obstacle edges are raised to this [m]
    self_collision: true
    check_base: false            # the base link is checked once per scene, not per state

  support:
    radius: 0.015                # r around each placement-face vertex [m]
    min_points: 3                # n support points within r [1]
    com_margin: 0.01             # centre of mass inside the support polygon by [m]
    band: 0.0                    # height band of the support polygon's points [m]; 0 = radius
    edge_spacing: 0.015          # edge points this far apart get the vertex test (overhang) [m]
    mask_step: 0.005             # grid of the screening raster of the support test [m]

  placement:
    release_clearance: 0.002     # the object is let go this far above its support [m]
    contact_tolerance: 0.02      # lowest slab left out of the object's collision check [m]
    object_margin: 0.005         # clearance of the object at the placement [m]; motion: half
    max_face_tilt: 0.035         # the grasp must hold a face this close to level [rad]
    screen: true                 # cheap vectorised tests before IK and FCL
    check_approach: true         # the descent onto a placement must have IK and be free

  tree:
    yaw_splits: 4                # k [1]
    yaw_resolution: 0.0245436926   # 2 pi / 256 [rad]
    position_resolution: 0.02    # [m]
    min_points: 4                # [1]
    position_jitter: 0.003       # [m]
    cell_step: 0.01              # cells the search accounts for (NO_PLACEMENT needs all) [m]
    cell_yaws: 32                # yaw cells over [-pi, pi) [1]

  mcts:
    exploration: 0.5             # UCB1 c [1]
    arm_weight: 0.25
    object_weight: 0.25
    stability_weight: 0.25
    objective_weight: 0.25
    improvement_tolerance: 1.0e-4   # [objective units, m for lowest-first]
    max_rollouts: 0              # 0 = until the deadline
    stop_at_bound: true          # stop when nothing better can exist
    prune_regions: true          # close regions that cannot tie with the best placement
    regions_by_bound: true       # open regions lowest first
    batch: 8                     # samples per rollout, screened together [1]
    sweep_chunk: 256             # cells screened per sweep step while nothing is found [1]
    area_prior: true             # weight the root's regions by their point count

  objective:
    kind: lowest                 # lowest | clearance | packing
    clearance_weight: 0.1        # [1]
    max_clearance: 0.10          # [m]
    packing_weight: 0.1          # [1]
    step_tolerance: 0.01         # obstacles lower than bottom + this do not limit clearance [m]

  motion:
    planning_time: 0.15          # RRTConnect per call [s]
    transit_attempts: 3          # calls while the deadline allows (OMPL keeps its trees) [1]
    retry_lift: 0.15             # no transit found: once more from a descent this much higher [m]
    retime_reserve: 0.05         # the transit planner leaves this much of the deadline [s]
    range: 0.0                   # RRTConnect step [rad]; 0 = OMPL's default
    resolution: 0.04             # OMPL edge checking [rad]
    check_resolution: 0.015      # final re-check of the whole path [rad]
    simplify_time: 0.02          # shortcutting [s]
    approach_height: 0.05        # shortest straight descent [m]
    approach_clearance: 0.02     # descent starts with the object this far above obstacles [m]
    approach_margin: 0.03        # obstacles this close to the footprint count [m]
    descent_step: 0.01           # IK spacing on the descent [m]
    max_joint_jump: 0.15         # between descent steps [rad]
    descent_speed: 0.10          # tool speed limit on the descent [m/s]
    log_level: error             # OMPL console output: debug | info | warn | error | none
    timing:
      velocity_scale: 0.5        # of the URDF velocity limits [1]
      acceleration_scale: 0.5    # of acceleration_limits [1]
      acceleration_limits: [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]   # Panda [rad/s^2]
      sample_period: 0.01        # [s]
      headroom: 0.95             # TOPP-RA plans within this share of the scaled limits [1]
      gridpoints: 200            # TOPP-RA: 8 grid points per waypoint, at most this [1]
      min_gridpoints: 50         # and at least this [1]

  grid:                          # the exhaustive baseline
    step: 0.01                   # [m]
    yaw_steps: 16                # [1]
