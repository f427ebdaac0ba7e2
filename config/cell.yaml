# The robot cell: world frame, the known roller container, the camera and the robot base.
# World frame: origin at the centre of the container floor's top surface, +z up, +y along the
# container's long side, +x away from the robot.
world_frame: world

container:
  # Inner size of the floor [m], x then y; the floor's top surface is at z = 0.
  inner_size: [0.60, 0.80]
  # Height of the walls above the floor's top surface [m].
  wall_height: 0.45
  # Wall and floor thickness [m].
  wall_thickness: 0.02
  floor_thickness: 0.03

camera:
  # Pose of camera_depth_optical_frame in the world at the pre-place configuration:
  # looking straight down (optical z = -world z), image x along world +y, image y along world +x.
  frame_id: camera_depth_optical_frame
  position: [0.0, 0.0, 0.85]
  # Quaternion (x, y, z, w) of the rotation with columns x_opt = +y, y_opt = +x, z_opt = -z.
  orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]

robot:
  # The default cell's robot: a UR10 with a vacuum tool (config/planner.yaml's robot section;
  # config/cell_panda.yaml with config/planner_panda.yaml is the Panda cell).
  # Pose of the robot's base link in the world [m, quaternion x y z w]: on a pedestal behind the
  # container's -x wall, chosen by the share of the container floor reachable top-down
  # (python -m placing_eval.planner.reach_figure --choose-base --grid 0.04: x -0.6 .. -0.9 m, z 0.3 ..
  # 0.7 m). All 35 candidates reach 100 % with the tool at the tallest object's height; the tie
  # went to the best share with the tool at the lowest object's (97.4 %, 65 % of the yaws by
  # the planner's own IK from the pre-place pose).
  base_position: [-0.60, 0.0, 0.40]
  base_orientation: [0.0, 0.0, 0.0, 1.0]
