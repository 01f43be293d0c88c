#include "cmhanet_ros/node_options.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "cmhanet/errors.hpp"
#include "cmhanet/registration_parameters.hpp"
#include "cmhanet_ros/odometry.hpp"
#include "cmhanet_ros/parameter_reader.hpp"

namespace cmhanet_ros {

namespace {

ParameterCheck<std::string> frameName(bool may_be_empty) {
  return [may_be_empty](const std::string& v) {
    if (v.empty()) return may_be_empty ? std::string() : std::string("must name a frame");
    return frameIdProblem(v);
  };
}

ParameterCheck<int> intRange(int lo, int hi) { return inRange<int>(lo, hi); }
ParameterCheck<double> range(double lo, double hi) { return inRange<double>(lo, hi); }
ParameterCheck<double> nonNegative() { return atLeast<double>(0.0); }
ParameterCheck<double> fraction() { return inRange<double>(0.0, 1.0); }

void readInitialPose(ParameterReader& in, Eigen::Matrix4d& pose) {
  std::string text;
  if (!in.read("initial_pose", text) || text.empty()) return;
  std::istringstream words(text);
  double v[6];
  for (double& x : v)
    if (!(words >> x)) {
      in.refuse("initial_pose", "expected \"x y z roll pitch yaw\" (m, rad), got '" + text + "'; keeping identity");
      return;
    }
  if (const std::string why = poseProblem(v[0], v[1], v[2], v[3], v[4], v[5]); !why.empty()) {
    in.refuse("initial_pose", "'" + text + "': " + why + "; keeping identity");
    return;
  }
  pose = poseFromXyzRpy(v[0], v[1], v[2], v[3], v[4], v[5]);
}

void readRegistration(ParameterReader& in, const std::string& model, cmhanet::RegistrationOptions& r) {
  // method "auto": the network when a model file is given, else the classical front end.
  std::string method = "auto";
  in.read("method", method, oneOf({"auto", "classical", "cmhanet"}));
  r.method = method == "auto" ? (model.empty() ? "classical" : "cmhanet") : method;
  r.model_path = model;
  const cmhanet::RegistrationOptions defaults = r;
  for (const auto& p : cmhanet::registrationParameters()) readParameter(in, p, r);
  if (const std::string why = cmhanet::registrationOptionsProblem(r); !why.empty()) {
    in.refuse("depth_min/depth_max", why + "; keeping both defaults");
    r.depth = defaults.depth;
  }
}

void readOdometry(ParameterReader& in, FrameOdometryOptions& t) {
  in.read("keyframe_delta_trans", t.keyframe_delta_trans, above(0.0));
  in.read("keyframe_delta_angle", t.keyframe_delta_angle_deg, range(1e-3, 180.0));
  in.read("keyframe_min_inlier_fraction", t.keyframe_min_inlier_fraction, fraction());
  in.read("lost_retry_seconds", t.lost_retry_seconds, range(0.0, 3600.0));
  in.read("lost_chain_interval", t.lost_chain_interval, range(0.0, 3600.0));
  in.read("tracker_min_inlier_fraction", t.dense.min_inlier_fraction, range(1e-3, 0.999));
  in.read("tracker_max_rmse", t.dense.max_rmse, above(0.0));
  in.read("tracker_min_conditioning", t.dense.min_conditioning, nonNegative());
  in.read("tracker_finest_stride", t.dense.finest_stride, intRange(1, 8));
  in.read("tracker_photometric_weight", t.dense.photometric_weight, range(0.0, 0.999));
  auto& n = t.step_noise;
  std::vector<double> noise{n.trans_m, n.trans_per_m, n.trans_per_rad, n.rot_rad, n.rot_per_rad};
  if (in.read("tracker_step_noise", noise, ParameterCheck<std::vector<double>>([](const std::vector<double>& v) {
                if (v.size() == 5 && std::all_of(v.begin(), v.end(), [](double x) { return x >= 0.0 && x < 1e3; }))
                  return std::string();
                return std::string("needs 5 values in [0, 1000): [m, m per m, m per rad, rad, rad per rad]");
              })))
    n = {noise[0], noise[1], noise[2], noise[3], noise[4]};
}

}  // namespace

NodeOptions loadNodeOptions(const ros::NodeHandle& pnh, ParameterReport* report) {
  NodeOptions o;
  ParameterReader in(pnh);
  in.declare("diagnostic_period");  // diagnostic_updater's own
  in.read("frame_id", o.frame_id, frameName(true));
  if (o.frame_id == "none") o.frame_id.clear();  // roslaunch cannot pass an empty arg from the command line
  in.read("odom_frame_id", o.odom_frame_id, frameName(false));
  in.read("guess_frame_id", o.guess_frame_id, frameName(true));
  in.read("wait_for_transform_duration", o.wait_for_transform_duration, range(0.0, 10.0));
  in.read("publish_null_when_lost", o.publish_null_when_lost);
  readInitialPose(in, o.initial_pose);
  in.read("publish_tf", o.publish_tf);
  in.read("subscribe_cloud", o.subscribe_cloud);
  in.read("rgb/image_transport", o.rgb_transport, oneOf({"raw", "compressed"}));
  in.read("depth/image_transport", o.depth_transport, oneOf({"raw", "compressedDepth"}));
  in.read("max_image_pixels", o.max_image_pixels, intRange(64 * 64, 1 << 28));
  in.read("approx_sync", o.approx_sync);
  in.read("approx_sync_max_interval", o.approx_sync_max_interval, range(0.0, 10.0));
  in.read("topic_queue_size", o.topic_queue_size, intRange(1, 1000));
  // Each queued set holds decoded images: a few seconds of a 30 Hz camera at most.
  in.read("sync_queue_size", o.sync_queue_size, intRange(1, 100));
  in.read("model", o.model);
  if (o.model == "none") o.model.clear();  // roslaunch cannot pass an empty arg from the command line
  int max_keyframes = static_cast<int>(o.max_keyframes);
  if (in.read("max_keyframes", max_keyframes, intRange(1, 100000))) o.max_keyframes = max_keyframes;
  in.read("warn_period", o.warn_period, range(0.1, 3600.0));
  in.read("marker_target_offset", o.marker_target_offset,
          ParameterCheck<std::vector<double>>([](const std::vector<double>& v) {
            if (v.size() == 3 && std::all_of(v.begin(), v.end(), [](double x) { return std::abs(x) <= 100.0; }))
              return std::string();
            return std::string("needs [x, y, z], each within 100 m");
          }));
  readRegistration(in, o.model, o.registration);
  in.read("register_cross_check", o.register_cross_check);
  readOdometry(in, o.odometry);
  o.odometry.dense.depth = o.registration.depth;
  auto& k = o.keyframes;
  in.read("keyframe_check_max_translation", k.max_disagreement_m, above(0.0));
  in.read("keyframe_check_max_rotation", k.max_disagreement_deg, range(1e-3, 180.0));
  in.read("keyframe_check_correct", k.correct);
  int candidates = static_cast<int>(k.relocalise_candidates);
  if (in.read("relocalise_candidates", candidates, intRange(0, 100000))) k.relocalise_candidates = candidates;
  in.read("keyframe_check_nice", o.keyframe_check_nice, intRange(0, 19));
  if (report) {
    report->problems = in.problems();
    report->unknown = in.unknownNames();
  }
  return o;
}

}  // namespace cmhanet_ros
