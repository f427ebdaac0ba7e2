# What the perception node found in one camera frame, in the world frame.

# frame_id: the world frame; stamp: the stamp of the source cloud.
std_msgs/Header header

# Frame of the source cloud (for example camera_depth_optical_frame).
string source_frame_id

# Axis-aligned obstacle cuboids, N of them, row-major N x 3 [m]:
# obstacle_centers = [x0, y0, z0, x1, ...], obstacle_sizes = full edge lengths [sx0, sy0, sz0, ...].
float64[] obstacle_centers
float64[] obstacle_sizes

# Horizontal support regions, ordered by id.
HorizontalRegion[] regions

# The cropped, filtered points in the world frame (x, y, z float32; height 1). Regions index it.
sensor_msgs/PointCloud2 support_cloud

# Wall time the perception pipeline spent on this frame [s].
float64 processing_time
