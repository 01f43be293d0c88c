# What the last registration did, and why it failed when it did.
uint8 INITIALIZING = 0
uint8 TRACKING = 1
uint8 LOST = 2

Header header
bool success
uint8 state
string message            # human-readable reason (bad input, too few inliers, ...)
string front_end          # "cmhanet" or "classical"
int32 inliers
float32 inlier_ratio
float32 overlap           # fraction of source points with a target neighbour after refinement
string[] stage_names      # per-stage timings, same length as stage_seconds
float32[] stage_seconds
uint32 frames_received
uint32 frames_processed
uint32 frames_dropped     # replaced by a newer frame before the worker reached them
uint32 frames_rejected    # bad input
uint32 keyframe_id
float32 latency_seconds   # ROS time at publication minus the frame stamp
