# One stable, collision-free, reachable placement found by the planner.

# Object pose in the world frame (the object frame is the centre of its bounding box).
geometry_msgs/Pose pose

# Objective value; higher is better. The default objective is -z of the object's bottom face [m].
float64 objective

# Id of the Scene region the object stands on.
uint32 region_id

# Joint positions of the arm at the placement [rad or m, in the trajectory's joint order].
float64[] joint_positions
