#include "cmhanet_ros/node_parameters.hpp"

#include <sstream>

#include "cmhanet/registration/registration_parameters.hpp"
#include "cmhanet_ros/odometry.hpp"

namespace cmhanet_ros {

namespace {

using cmhanet::ParameterValue;
using Entry = cmhanet::Parameter<NodeOptions>;

template <typename T, typename Field>
Entry bound(std::string name, std::string group, std::string doc, Field field,
            double min = -std::numeric_limits<double>::infinity(),
            double max = std::numeric_limits<double>::infinity()) {
  return cmhanet::boundParameter<T, NodeOptions>(std::move(name), std::move(group), std::move(doc), field, min, max);
}

Entry choice(std::string name, std::string group, std::string doc, std::string NodeOptions::*field,
             std::vector<std::string> choices) {
  Entry e = bound<std::string>(std::move(name), std::move(group), std::move(doc),
                               [field](NodeOptions& o) -> std::string& { return o.*field; });
  e.choices = std::move(choices);
  return e;
}

// A tf frame name; `may_be_empty`: "" (or "none", which roslaunch can pass) too.
Entry frame(std::string name, std::string doc, std::string NodeOptions::*field, bool may_be_empty) {
  Entry e = bound<std::string>(std::move(name), "frames", std::move(doc),
                               [field](NodeOptions& o) -> std::string& { return o.*field; });
  e.rule = [may_be_empty](const ParameterValue& v) {
    const std::string& id = std::get<std::string>(v);
    if (id.empty() || id == "none") return may_be_empty ? std::string() : std::string("must name a frame");
    return frameIdProblem(id);
  };
  e.rule_text = may_be_empty ? "a tf frame name, or \"\" / none" : "a tf frame name";
  return e;
}

// "x y z roll pitch yaw" (m, rad) -> the pose; the problem, or "" when `pose` was set.
std::string parseXyzRpy(const std::string& text, Eigen::Matrix4d* pose) {
  if (text.empty()) {
    if (pose) pose->setIdentity();
    return "";
  }
  std::istringstream words(text);
  double v[6];
  for (double& x : v)
    if (!(words >> x)) return "expected \"x y z roll pitch yaw\" (m, rad)";
  if (std::string rest; words >> rest) return "expected \"x y z roll pitch yaw\" (m, rad)";
  if (const std::string why = poseProblem(v[0], v[1], v[2], v[3], v[4], v[5]); !why.empty()) return why;
  if (pose) *pose = poseFromXyzRpy(v[0], v[1], v[2], v[3], v[4], v[5]);
  return "";
}

std::vector<Entry> makeTable() {
  const std::string frames = "frames", inputs = "inputs", reg = "registration", tracking = "tracking",
                    keyframes = "keyframes", loops = "loop closing", display = "display";
  std::vector<Entry> t;
  t.push_back(frame("odom_frame_id", "parent frame of the published tf", &NodeOptions::odom_frame_id, false));
  t.push_back(frame("frame_id", "the moving frame; \"\" or none: the colour image's", &NodeOptions::frame_id, true));
  t.push_back(bound<double>(
      "wait_for_transform_duration", frames, "s to wait for frame_id <- camera on tf",
      [](NodeOptions& o) -> double& { return o.wait_for_transform_duration; }, 0.0, 10.0));
  t.push_back(bound<bool>("publish_tf", frames, "publish tf odom_frame_id -> frame_id",
                          [](NodeOptions& o) -> bool& { return o.publish_tf; }));
  t.push_back(frame("guess_frame_id", "another odometry's frame whose motion predicts the tracker's",
                    &NodeOptions::guess_frame_id, true));
  t.push_back(bound<bool>("publish_null_when_lost", frames, "a zero-pose odom message for each lost frame",
                          [](NodeOptions& o) -> bool& { return o.publish_null_when_lost; }));
  Entry initial;
  initial.name = "initial_pose";
  initial.group = frames;
  initial.doc = "\"x y z roll pitch yaw\" (m, rad) of the base in odom at the origin; \"\" = identity";
  initial.fallback = std::string();
  initial.get = [](const NodeOptions&) { return ParameterValue(std::string()); };
  initial.set = [](NodeOptions& o, const ParameterValue& v) { parseXyzRpy(std::get<std::string>(v), &o.initial_pose); };
  initial.rule = [](const ParameterValue& v) { return parseXyzRpy(std::get<std::string>(v), nullptr); };
  initial.rule_text = "\"x y z roll pitch yaw\", or \"\"";
  t.push_back(initial);
  t.push_back(bound<bool>("subscribe_cloud", inputs, "organized `cloud` instead of `depth/image`",
                          [](NodeOptions& o) -> bool& { return o.subscribe_cloud; }));
  t.push_back(choice("rgb/image_transport", inputs, "rgb/image, or rgb/image/compressed (JPEG, PNG)",
                     &NodeOptions::rgb_transport, {"raw", "compressed"}));
  t.push_back(choice("depth/image_transport", inputs, "depth/image, or depth/image/compressedDepth (PNG)",
                     &NodeOptions::depth_transport, {"raw", "compressedDepth"}));
  t.push_back(bound<int>(
      "max_image_pixels", inputs, "a compressed image claiming more pixels is refused before decoding",
      [](NodeOptions& o) -> int& { return o.max_image_pixels; }, 64 * 64, 1 << 28));
  t.push_back(bound<bool>("approx_sync", inputs, "ApproximateTime; false = ExactTime",
                          [](NodeOptions& o) -> bool& { return o.approx_sync; }));
  t.push_back(bound<double>(
      "approx_sync_max_interval", inputs, "s; max stamp spread of one set (0 = no limit)",
      [](NodeOptions& o) -> double& { return o.approx_sync_max_interval; }, 0.0, 10.0));
  t.push_back(bound<int>(
      "topic_queue_size", inputs, "per input subscriber", [](NodeOptions& o) -> int& { return o.topic_queue_size; }, 1,
      1000));
  // Each queued set holds decoded images: a few seconds of a 30 Hz camera at most.
  t.push_back(bound<int>(
      "sync_queue_size", inputs, "synchroniser queue", [](NodeOptions& o) -> int& { return o.sync_queue_size; }, 1,
      100));
  t.push_back(bound<double>(
      "warn_period", inputs, "s without a synchronised frame before explaining why",
      [](NodeOptions& o) -> double& { return o.warn_period; }, 0.1, 3600.0));
  t.push_back(choice("method", reg, "auto: cmhanet when `model` is set, else classical", &NodeOptions::method,
                     {"auto", "classical", "cmhanet"}));
  t.push_back(bound<std::string>("model", reg,
                                 "CMHANet model file (the launch files pass the shipped one); \"\" or none = classical",
                                 [](NodeOptions& o) -> std::string& { return o.model; }));
  t.push_back(bound<bool>("register_cross_check", reg, "the ~register service cross-checks whatever cross_check says",
                          [](NodeOptions& o) -> bool& { return o.register_cross_check; }));
  t.push_back(bound<double>(
      "tracker_min_inlier_fraction", tracking, "lost when fewer valid pixels find a partner",
      [](NodeOptions& o) -> double& { return o.odometry.dense.min_inlier_fraction; }, 1e-3, 0.999));
  t.push_back(bound<double>(
      "tracker_max_rmse", tracking, "... or the point-to-plane residual exceeds this (m)",
      [](NodeOptions& o) -> double& { return o.odometry.dense.max_rmse; }, 1e-6, 1.0));
  t.push_back(bound<double>(
      "tracker_min_conditioning", tracking, "... or the geometry leaves a direction unconstrained",
      [](NodeOptions& o) -> double& { return o.odometry.dense.min_conditioning; }, 0.0, 1.0));
  t.push_back(bound<int>(
      "tracker_finest_stride", tracking, "pixel stride while iterating at the finest level",
      [](NodeOptions& o) -> int& { return o.odometry.dense.finest_stride; }, 1, 8));
  t.push_back(bound<double>(
      "tracker_photometric_weight", tracking, "share of the colour term beside point-to-plane",
      [](NodeOptions& o) -> double& { return o.odometry.dense.photometric_weight; }, 0.0, 0.999));
  Entry noise;
  noise.name = "tracker_step_noise";
  noise.group = tracking;
  noise.doc = "odom covariance of a step: [m, m per m, m per rad, rad, rad per rad]";
  noise.min = 0.0;
  noise.max = 1000.0;
  noise.min_count = noise.max_count = 5;
  noise.get = [](const NodeOptions& o) {
    const auto& n = o.odometry.step_noise;
    return ParameterValue(std::vector<double>{n.trans_m, n.trans_per_m, n.trans_per_rad, n.rot_rad, n.rot_per_rad});
  };
  noise.set = [](NodeOptions& o, const ParameterValue& v) {
    const auto& n = std::get<std::vector<double>>(v);
    o.odometry.step_noise = {n[0], n[1], n[2], n[3], n[4]};
  };
  noise.fallback = noise.get(NodeOptions{});
  t.push_back(noise);
  t.push_back(bound<double>(
      "keyframe_delta_trans", tracking, "m from the keyframe before a new one",
      [](NodeOptions& o) -> double& { return o.odometry.keyframe_delta_trans; }, 1e-6, 100.0));
  t.push_back(bound<double>(
      "keyframe_delta_angle", tracking, "deg from the keyframe before a new one",
      [](NodeOptions& o) -> double& { return o.odometry.keyframe_delta_angle_deg; }, 1e-3, 180.0));
  t.push_back(bound<double>(
      "keyframe_min_inlier_fraction", tracking, "fewer tracked pixels also make a new keyframe",
      [](NodeOptions& o) -> double& { return o.odometry.keyframe_min_inlier_fraction; }, 0.0, 1.0));
  t.push_back(bound<double>(
      "lost_retry_seconds", tracking, "s after a loss that frames are also tried against the last keyframe",
      [](NodeOptions& o) -> double& { return o.odometry.lost_retry_seconds; }, 0.0, 3600.0));
  t.push_back(bound<double>(
      "lost_chain_interval", tracking, "s between frames taken along the lost chain",
      [](NodeOptions& o) -> double& { return o.odometry.lost_chain_interval; }, 0.0, 3600.0));
  t.push_back(bound<int>(
      "max_keyframes", keyframes, "store size; the oldest keyframe goes first",
      [](NodeOptions& o) -> size_t& { return o.max_keyframes; }, 1, 100000));
  t.push_back(bound<double>(
      "keyframe_check_max_translation", keyframes, "m; a keyframe registered farther from its step disagrees",
      [](NodeOptions& o) -> double& { return o.keyframes.max_disagreement_m; }, 1e-6, 100.0));
  t.push_back(bound<double>(
      "keyframe_check_max_rotation", keyframes, "deg",
      [](NodeOptions& o) -> double& { return o.keyframes.max_disagreement_deg; }, 1e-3, 180.0));
  t.push_back(bound<bool>("keyframe_check_correct", keyframes,
                          "on disagreement, move the keyframe to the global result",
                          [](NodeOptions& o) -> bool& { return o.keyframes.correct; }));
  t.push_back(bound<int>(
      "relocalise_candidates", keyframes, "when lost: keyframes tried, nearest first; 0 = all",
      [](NodeOptions& o) -> size_t& { return o.keyframes.relocalise_candidates; }, 0, 100000));
  t.push_back(bound<int>(
      "keyframe_check_nice", keyframes, "nice value of the keyframe-check thread above the node's (0 = off)",
      [](NodeOptions& o) -> int& { return o.keyframe_check_nice; }, 0, 19));
  t.push_back(bound<bool>("loop_closure", loops, "close loops in a keyframe pose graph; publish map -> odom",
                          [](NodeOptions& o) -> bool& { return o.loops.enabled; }));
  t.push_back(
      frame("map_frame_id", "parent of odom_frame_id while loop_closure is on", &NodeOptions::map_frame_id, false));
  t.push_back(bound<std::string>(
      "map_file", loops, "directory of a saved map (~save_map) to localise in at start; \"\" or none = a new map",
      [](NodeOptions& o) -> std::string& { return o.map_file; }));
  t.push_back(bound<double>(
      "loop_search_radius", loops, "m; keyframes this near the new one (plus the drift allowance) are candidates",
      [](NodeOptions& o) -> double& { return o.loops.search_radius_m; }, 0.0, 100.0));
  t.push_back(bound<double>(
      "loop_search_per_m", loops, "search radius added per metre of path between the two keyframes",
      [](NodeOptions& o) -> double& { return o.loops.search_per_m; }, 0.0, 10.0));
  t.push_back(bound<double>(
      "loop_min_travel", loops, "m of path between two keyframes before one revisits the other",
      [](NodeOptions& o) -> double& { return o.loops.min_travel_m; }, 0.0, 10000.0));
  Entry offset = bound<std::vector<double>>(
      "marker_target_offset", display, "m in odom, shift of the target ends of correspondence lines",
      [](NodeOptions& o) -> std::vector<double>& { return o.marker_target_offset; }, -100.0, 100.0);
  offset.min_count = offset.max_count = 3;
  t.push_back(offset);
  return t;
}

}  // namespace

const std::vector<cmhanet::Parameter<NodeOptions>>& nodeParameters() {
  static const std::vector<Entry> table = makeTable();
  return table;
}

std::string parametersJson() {
  std::vector<const cmhanet::ParameterSpec*> specs;
  for (const auto& p : nodeParameters()) specs.push_back(&p);
  for (const auto& p : cmhanet::registrationParameters()) specs.push_back(&p);
  return cmhanet::parametersJson(specs, false);
}

}  // namespace cmhanet_ros
