# The Panda robot cell: the container and camera of config/cell.yaml, a Panda on its base.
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
  # The Panda cell's robot: a Franka Emika Panda with its hand (config/planner_panda.yaml).
  # Pose of the robot's base link in the world [m, quaternion x y z w].
  base_position: [-0.55, 0.0, 0.30]
  base_orientation: [0.0, 0.0, 0.0, 1.0]
