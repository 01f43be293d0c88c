# What the last frame's tracking did, and why it failed when it did.
uint8 INITIALIZING = 0
uint8 TRACKING = 1
uint8 LOST = 2

Header header
bool success
uint8 state
string message            # human-readable reason (bad input, too few inliers, ...)
string front_end          # "dense_tracker" for tracked frames; "cmhanet" or "classical" for failures before it
int32 inliers
float32 inlier_ratio
float32 overlap           # fraction of source points with a target neighbour after refinement
string[] stage_names      # per-stage timings, same length as stage_seconds
float32[] stage_seconds
uint32 frames_received
uint32 frames_processed
uint32 frames_dropped     # replaced by a newer frame before the worker reached them
uint32 frames_rejected    # bad input
uint32 frames_lost        # processed, but the tracker failed (no tf for them)
uint32 keyframe_checks         # keyframes registered globally against the previous one
uint32 keyframe_disagreements  # of them, the global front end disagreed with the tracker
uint32 keyframe_disagreements_kept  # of those, the tracked step kept: the frames supported it as well (success test)
uint32 relocalisations         # LOST frames relocalised against the keyframe store
uint32 keyframe_id
float32 latency_seconds   # ROS time at publication minus the frame stamp
uint32 loop_candidates         # keyframes registered to a keyframe they may revisit
uint32 loop_closures_verified  # of them, claimed by the global front end
uint32 loop_closures_accepted  # of those, in the pose graph now
uint32 loop_closures_rejected  # verified, but refused or dropped by the graph
float32 global_confidence      # p(right) of the last keyframe check or relocalisation (NaN: none yet, or no confidence file beside the model)
uint32 map_keyframes           # of the loaded map (map_file, ~load_map); 0: none loaded
bool map_localised             # a keyframe is registered to the loaded map: map -> odom is published
