# A horizontal support region found by HoPE region growing, in the world frame of the Scene.

# Identifier, unique within one Scene (not tracked across frames).
uint32 id

# Mean height of the region's points [m].
float64 height

# Centroid of the region's points [m].
geometry_msgs/Point centroid

# Horizontal principal axes of the region's points (unit vectors, z = 0, right-handed with +z):
# major_axis carries the larger variance.
geometry_msgs/Vector3 major_axis
geometry_msgs/Vector3 minor_axis

# Area of the outline polygon [m^2].
float64 area

# Angle between the least-squares plane normal and +z [rad].
float64 tilt

# Surface variation l0 / (l0 + l1 + l2) of the point covariance, l0 the smallest eigenvalue [1].
float64 curvature

# Outline polygon in the horizontal plane, counter-clockwise seen from above, z = height [m].
geometry_msgs/Point32[] outline

# Indices of the region's points into Scene.support_cloud.
uint32[] point_indices
