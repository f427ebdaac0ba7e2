# A table-top cell: objects are placed on an open table instead of into a container.
# World frame: origin at the centre of the table top, +z up, +x away from the robot.
# Use it with perception_node and planner_node: -p cell_file:=<share>/config/cell_table.yaml
world_frame: world

table:
  # Size of the table top [m], x then y; its top surface is at z = 0.
  size: [1.00, 0.70]
  # Thickness of the top plate [m].
  thickness: 0.04

camera:
  # Pose of camera_depth_optical_frame in the world: looking straight down from 0.85 m.
  frame_id: camera_depth_optical_frame
  position: [0.0, 0.0, 0.85]
  orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]

robot:
  # Pose of the robot's base link in the world [m, quaternion x y z w].
  base_position: [-0.55, 0.0, 0.30]
  base_orientation: [0.0, 0.0, 0.0, 1.0]
