# The second robot cell's planner settings: a Franka Emika Panda with its hand (use it with
# config/cell_panda.yaml, which holds the Panda's base pose; planner_node: planner_file and
# cell_file). Only what differs from config/planner.yaml is here; every other key keeps the
# default written there. Units in brackets.
planner:
  robot:
    # Paths below example-robot-data's robots folder (or absolute).
    urdf: panda_description/urdf/panda.urdf
    srdf: panda_description/srdf/panda.srdf   # '' = no SRDF (neighbouring links only skipped)
    tool_frame: panda_hand_tcp
    arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
                 panda_joint6, panda_joint7]
    locked_joints: {panda_finger_joint1: 0.04, panda_finger_joint2: 0.04}   # fingers open [m]
    limit_margin: 0.02           # kept clear of the URDF position limits [rad]
    # Tool looking straight down at (0, 0, 0.75) m from the Panda cell's base [rad]; raw
    # joint values (preplace_tool_pose: [0.0, 0.0, 0.75, 0.0] would solve the same by IK).
    preplace_configuration: [0.0, -0.0416, 0.0, -1.8030, 0.0, 1.7614, 0.7854]
    preplace_tool_pose: []
    hand_links: [panda_hand]     # a grasped object must not overlap these
    gripper_links: [panda_hand, panda_leftfinger, panda_rightfinger]   # may touch the object
    payload: 3.0                 # rated payload [kg] (Franka datasheet); the hand is in the URDF
    tool: null                   # no tool beside the URDF's hand

  motion:
    timing:
      acceleration_limits: [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]   # Panda datasheet [rad/s^2]
