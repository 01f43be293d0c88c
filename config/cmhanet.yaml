# Parameters of cmhanet_ros/RegistrationNodelet (private namespace), as the launch files load them;
# doc/parameters.md lists each with its range (scripts/parameters_doc.py writes it from here).

# --- frames and tf (REP 105) ---
odom_frame_id: odom        # parent frame of the published tf and of ~aligned_cloud / markers
frame_id: base_link        # the moving frame: odom -> frame_id is published; base <- camera comes from tf at
                           # each image stamp. "" or none = the colour image's frame (a bare camera); a frame
                           # that already has a parent on tf (a driver's) is never taken over: refused with a message
wait_for_transform_duration: 0.2  # s to wait for frame_id <- camera on tf before a frame is refused
publish_tf: true           # publish tf odom_frame_id -> frame_id for every tracked frame
guess_frame_id: ""         # another odometry's frame (rtabmap's guess_frame_id, e.g. wheel odometry publishing
                           # guess_frame_id -> frame_id): its motion predicts the tracker's (instead of constant
                           # velocity), and odom -> guess_frame_id is published in place of odom -> frame_id
publish_null_when_lost: false  # true: for each LOST frame an odom message with a zero pose, identity rotation and
                               # 9999 on the covariance diagonals (rtabmap's "no pose")
initial_pose: ""           # "x y z roll pitch yaw" (m, rad): the base in odom at the origin; "" = identity

# --- inputs (rtabmap_ros names) ---
subscribe_cloud: false     # true: organized `cloud` (PointCloud2) instead of `depth/image`
rgb/image_transport: raw   # raw | compressed: rgb/image/compressed (JPEG/PNG), decoded with OpenCV
depth/image_transport: raw # raw | compressedDepth: depth/image/compressedDepth (PNG, 16UC1 or 32FC1); RVL is refused
max_image_pixels: 33554432 # a compressed image whose header claims more pixels (or another size than its
                           # camera_info) is refused before it is decoded
approx_sync: true          # ApproximateTime; false = ExactTime (identical stamps only)
approx_sync_max_interval: 0.02  # s; max stamp spread of one synchronised set (0 = no limit)
topic_queue_size: 5        # per input subscriber
sync_queue_size: 10        # synchroniser queue
warn_period: 5.0           # s without a synchronised frame before the node explains why

# --- registration ---
method: auto               # auto: cmhanet when `model` is set, else classical (FPFH) | classical | cmhanet
model: ""                  # CMHANet TorchScript file (the launch files pass the shipped one); "" or none = classical; one that cannot be loaded falls back to classical with an error
device: cpu                # cpu | cuda for the model (cuda without CUDA is refused, then classical)
estimator: auto            # auto = the front end's own (lgr for cmhanet, ransac for classical) | ransac | lgr | svd
plane_vote: 0.01           # lgr: what a match of dominant plane to dominant plane counts for in a pose's support (1: as any other)
lgr_consensus_seeds: 100   # lgr: up to this many more candidates, each from a set of matches agreeing on their lengths (0: the groups' poses only; why: doc/decisions/model-lgr-consensus.md)
lgr_consensus_matches: 1000  # lgr: those sets come from this many most confident matches (their agreement bits cost the square; why: doc/decisions/model-lgr-consensus.md)
voxel: 0.05                # m, feature grid; RANSAC inlier threshold = 1.5 x voxel
icp_voxel: 0.025           # m, ICP grid; ICP passes at 2 x and 0.8 x this distance
refine_icp: true           # point-to-plane ICP after the estimator (gives the covariance)
icp_distances: []          # m, one ICP pass per distance, coarse to fine ([]: 2 x and 0.8 x icp_voxel)
icp_iterations: 30         # at most, per ICP pass
mutual_filter: true        # classical: keep only mutual nearest FPFH matches
depth_min: 0.1             # m, nearer depth is invalid
depth_max: 4.0             # m, farther depth is invalid
threads: 1                 # threads of the global front end (libtorch, OpenMP); the frame-rate tracker has a thread of its own
# The success test, the same for both front ends (chosen on the training scenes by bench/research/fit_runs.sh;
# why: doc/decisions/success-test.md):
min_inliers: 5             # success needs this many matches within the inlier threshold ...
min_inlier_ratio: 0.02     # ... this fraction of the matches as inliers ...
min_overlap: 0.2           # ... this estimated overlap (fraction of source points) ...
min_fitness: 0.1           # ... this ICP fitness (share of ICP points with a target within the last pass's distance) ...
max_rmse: 0.0085           # ... at most this ICP point-to-plane residual (m) ...
max_free_space: 0.02       # ... at most this share of either frame's points in the space the other camera saw through ...
min_structure_overlap: 0.05  # ... this overlap of what lies off each frame's dominant plane (floor, wall) ...
min_colour_agreement: 0.45   # ... and this grey-level correlation of the points ICP paired (-1: off; unjudged passes)
uniqueness_check: true     # ... and no distinct pose found by ICP started nearby passes as well (else "ambiguous")
uniqueness_probe_deg: 20.0 # the check restarts ICP from the pose turned +-this about each axis ...
uniqueness_probe_m: 0.2    # ... and moved +-this along each (m) ...
uniqueness_fitness_ratio: 0.9   # ... and a distinct pose that passes with this share of the ICP fitness is a rival
classical_fallback: true   # with a model: a rejected network result is retried with the classical front end
cross_check: false         # with the fallback: the classical front end runs on every pair and the better evidence of two passing answers stands (twice the work)
register_cross_check: true # the ~register service cross-checks whatever cross_check says (tracking and relocalisation keep to cross_check)

# --- tracking (every frame: dense point-to-plane on the depth pyramid, no network) ---
tracker_min_inlier_fraction: 0.35  # lost when fewer of the frame's valid pixels find a partner ...
tracker_max_rmse: 0.012            # ... or the point-to-plane residual exceeds this (m) ...
tracker_min_conditioning: 1.0e-4   # ... or the geometry leaves a direction unconstrained
tracker_finest_stride: 2           # every 2nd pixel each way while iterating at 320x240 (the test uses all)
tracker_photometric_weight: 0.5    # share of the colour term beside point-to-plane (0 = depth alone)
# odom covariance: each step from the keyframe gets, per axis, sigma_t = 3.75 mm + 5.6 % of
# its length + 0.03 m per radian turned and sigma_r = 0.002125 rad + 12.5 % of its angle, on
# top of the tracker's own (fitted on the training rooms: doc/decisions/odometry-covariance.md)
tracker_step_noise: [0.00375, 0.05625, 0.03, 0.002125, 0.125]
keyframe_delta_trans: 0.10         # m from the keyframe before the frame becomes a keyframe
keyframe_delta_angle: 10.0         # deg from the keyframe before the frame becomes a keyframe
keyframe_min_inlier_fraction: 0.6  # fewer tracked pixels also make a new keyframe
lost_retry_seconds: 0.5            # while relocalising, frames are also tried against the last keyframe for this long after the loss, then tracked along the lost chain only
lost_chain_interval: 0.1           # while relocalising, a frame is taken only this long (s) after the chain's last one: the cores go to the relocalisation
max_keyframes: 100                 # store size; the oldest keyframe goes first

# --- the global front end on keyframes (its own thread, never blocks tracking) ---
keyframe_check_max_translation: 0.05  # m; a keyframe registered farther from its tracked step disagrees
keyframe_check_max_rotation: 5.0      # deg
keyframe_check_correct: true          # on disagreement, move the keyframe to the global result
relocalise_candidates: 10             # when LOST: keyframes tried, nearest to the last pose first; 0 = all
keyframe_check_nice: 5                # the keyframe-check thread's nice value above the node's (Linux): on a busy computer checks give way to the tracker and to relocalisation (0 = off)

# --- loop closing: a keyframe pose graph (Ceres) and map -> odom (REP 105) ---
loop_closure: true        # each checked keyframe is registered to a keyframe it may revisit; the solved graph gives map -> odom
map_frame_id: map         # parent of odom_frame_id on tf while loop_closure is on
map_file: ""              # a saved map's directory (~save_map writes one): the node localises in it first, and map -> odom waits until it has; "" or none = a new map
loop_search_radius: 0.5   # m; a keyframe within this of the new one (plus loop_search_per_m of the path between them) is a candidate
loop_search_per_m: 0.1    # the search grows with the path travelled, as drift does
loop_min_travel: 0.5      # m of path between two keyframes before one counts as revisiting the other

# --- visualisation ---
marker_target_offset: [0.0, 0.0, 0.3]  # m in odom, shift of the target ends of correspondence lines (up for a z-up base): good matches then show as parallel lines, bad ones cross
