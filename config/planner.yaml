# Placement planner settings (placing_planner.planner.load_planner_config). Every key is optional:
# a missing one keeps the default written here; an unknown one is refused. Units in brackets.
planner:
  motion_fraction: 0.3           # share of a request's time budget kept for motion planning [1]
  max_motion_time: 5.0           # at most this much of it [s]
  max_motion_attempts: 3         # ranked placements tried for a motion [1]
  candidate_separation: 0.02     # candidates on one region are further apart than this [m]
  motion_tie: 0.0005             # placements this close to the best: quickest move first [m]
  default_mass: 1.0              # mass of a box given only by its size [kg]
  rollout_budget: 0              # 0: deadline mode (anytime); N > 0: the search checks N
                                 # placements whatever the clock says (deterministic per seed)
  deterministic_ik_time: 1.0     # IK time limit in rollout mode, so only iterations bind [s]
  catalog: ''                    # objects file; '' = this package's config/objects.yaml

  # The robot of the cell. This file is the default cell (with config/cell.yaml): a UR10 with
  # a vacuum tool. config/planner_panda.yaml (with config/cell_panda.yaml) is the second cell, a
  # Franka Panda with its hand: a cell is chosen by giving both files, e.g. planner_node's
  # planner_file and cell_file parameters. The base pose is the cell file's (robot section).
  # The robot section is complete: a missing key falls back to the Panda's value
  # (placing_planner.robot.RobotConfig), not to anything written here.
  robot:
    # Paths below example-robot-data's robots folder (or absolute).
    urdf: ur_description/urdf/ur10_robot.urdf
    srdf: ''                     # none ships for the UR10: neighbouring links only skipped
    tool_frame: vacuum_tcp       # the tool's TCP (tool.tcp_frame): the suction cup's lip
    arm_joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint,
                 wrist_2_joint, wrist_3_joint]
    locked_joints: {}
    # {joint: [lower, upper]} narrowing the URDF's limits [rad]. None: the UR10's +-2 pi (the
    # elbow +-pi). Clamped at +-pi, the planner's short IK from the pre-place seed failed on
    # 14-24 % of top-down floor targets of random yaw (wrists at their limits); at +-2 pi on
    # none of 800.
    joint_limits: {}
    limit_margin: 0.02           # kept clear of the position limits [rad]
    # Pre-place: the tool looking straight down at (0, 0, 0.75) m, x axis at yaw 0 [m, m, m,
    # rad], solved by IK at start from preplace_configuration (elbow up, wrist down) as the
    # seed. Leave preplace_tool_pose empty ([]) to use preplace_configuration as it is.
    preplace_tool_pose: [0.0, 0.0, 0.75, 0.0]
    preplace_configuration: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
    hand_links: [vacuum_body]    # a grasped object must not overlap these
    gripper_links: [vacuum_cup]  # may touch the object
    payload: 10.0                # rated payload at the flange [kg] (UR10); the tool counts
    # Checked with 2000 random configurations (test_robot_ur10.py): no pair of non-neighbouring
    # links touches in all of them, so none is allowed beside the neighbours.
    allowed_collision_pairs: []
    tool:                        # a vacuum gripper on the flange, as a simple collision model
      mount_frame: tool0         # UR flange frame, z out of the flange
      tcp_frame: vacuum_tcp      # added at the cup's lip, z along the approach
      mass: 0.8                  # [kg]
      parts:                     # cylinders about the flange's z, from the flange outward [m]
        - {name: vacuum_flange, radius: 0.045, length: 0.02}   # adapter plate
        # A long extension keeps the wrist above the 0.45 m walls with the tool at the tallest
        # object's height (0.17 m): with 0.10 m the planner's IK from the pre-place pose put
        # the wrist into the near wall for a third of the floor (reach_figure, direct share).
        - {name: vacuum_body, radius: 0.03, length: 0.20}      # ejector and extension
        - {name: vacuum_cup, radius: 0.04, length: 0.03}       # bellows cup, 80 mm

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
    smoothing: 0.015             # a region's points count at its plane plus their mean residual within this [m]

  placement:
    release_clearance: 0.002     # the object is let go this far above its support [m]
    contact_tolerance: 0.02      # lowest slab left out of the object's collision check [m]
    object_margin: 0.005         # clearance of the object at the placement [m]; motion: half
    max_face_tilt: 0.035         # the grasp must hold a face this close to level [rad]
    screen: true                 # cheap vectorised tests before IK and FCL
    check_approach: true         # the descent onto a placement must have IK and be free

  tree:
    yaw_splits: 4                # k [1]
    yaw_resolution: 0.02454369260617026   # 2 pi / 256 [rad]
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
    max_batch: 1024              # doubled up to this while a batch has no survivors [1]
    sweep_chunk: 256             # cells screened per sweep step (the regions take turns) [1]
    sweep_gain: 0.01             # then only regions that may beat the best by more [m]
    area_prior: true             # weight the root's regions by their point count

  objective:
    kind: lowest                 # lowest | clearance | packing
    clearance_weight: 0.1        # [1]
    max_clearance: 0.10          # [m]
    packing_weight: 0.1          # [1]
    step_tolerance: 0.01         # obstacles lower than bottom + this do not limit clearance [m]

  motion:
    planning_time: 0.15          # RRTConnect per call [s]
    seeded_iterations: 300       # rollout mode: RRTConnect iterations per call instead [1]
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
    blend: true                  # the transit flows into the descent (no stops) where free
    blend_tolerance: 0.001       # ... keeping the last approach_height on the vertical [m]
    wrist_turns: true            # last joint turned by k pi where that is the same placement
    log_level: error             # OMPL console output: debug | info | warn | error | none
    timing:
      velocity_scale: 0.5        # of the URDF velocity limits [1]
      acceleration_scale: 0.5    # of acceleration_limits [1]
      # One per arm joint [rad/s^2]. The UR10 states none (only torques): 5.0 is the
      # conservative value of Universal Robots' MoveIt configuration (ur_moveit_config).
      acceleration_limits: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
      sample_period: 0.01        # [s]
      headroom: 0.95             # TOPP-RA plans within this share of the scaled limits [1]
      gridpoints: 200            # TOPP-RA: 8 grid points per waypoint, at most this [1]
      min_gridpoints: 50         # and at least this [1]
