# One matched point pair of a registration.
geometry_msgs/Point source  # in the source camera frame (metres)
geometry_msgs/Point target  # in the target camera frame (metres)
float32 weight              # matcher confidence in [0, 1]
int32 group                 # superpoint pair (LGR group); 0 for the classical front end
bool inlier                 # within the inlier threshold after the estimated transform
