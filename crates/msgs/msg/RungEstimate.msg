# A ladder rung's diameter estimated from RGB-D frames by the point count in a sphere and the
# image edges, fused over a window of frames by inverse-variance weights (eq. 3).

# Stamp of the newest fused frame; frame_id is the camera's optical frame.
std_msgs/Header header
# The rung's centre in header.frame_id; the orientation's x axis lies along the rung's axis.
geometry_msgs/Pose pose
# The fused diameter, metres.
float64 diameter_m
# Mean of the point-count diameters over the window, metres.
float64 point_mean_m
# Sample standard deviation of the point-count diameters, metres.
float64 point_std_m
# Mean of the image-edge diameters over the window, metres.
float64 edge_mean_m
# Sample standard deviation of the image-edge diameters, metres.
float64 edge_std_m
# Weight of the point-count mean in diameter_m (eq. 3); weight_point + weight_edge = 1.
float64 weight_point
# Weight of the image-edge mean in diameter_m.
float64 weight_edge
# How many frames entered the estimate.
uint32 frames_fused
# Which estimate diameter_m is: "point", "edge" or "fused".
string method
