#include "cmhanet/core/errors.hpp"
#include "cmhanet_ros/registration_nodelet.hpp"
#include "cmhanet_ros/ros_output.hpp"

// The node's services: add_keyframe, register, reset, reset_to_pose, pause and
// resume (and rtabmap's names for them).

namespace cmhanet_ros {

bool RegistrationNodelet::addKeyframe(AddKeyframe::Request&, AddKeyframe::Response& res) {
  std::shared_ptr<const cmhanet::RgbdFrame> frame;
  {
    std::lock_guard<std::mutex> lock(pending_mutex_);
    frame = latest_frame_;
  }
  if (!frame) {
    res.success = false;
    res.message = "no synchronised frame received yet (see ~status and the diagnostics for why)";
    return true;
  }
  try {
    Keyframe keyframe;
    keyframe.stamp = frame->stamp;
    keyframe.frame_id = frame->frame_id;
    keyframe.frame = std::make_shared<const cmhanet::PreparedFrame>(registrar_->prepare(*frame));
    res.id = static_cast<uint32_t>(store_->add(keyframe));
    res.stamp = ros::Time(frame->stamp);
    res.frame_id = frame->frame_id;
    res.success = true;
    res.message = "stored keyframe " + std::to_string(res.id) + " (" + std::to_string(store_->size()) + " in store)";
  } catch (const std::exception& e) {  // InputError, or the front end's own failure
    res.success = false;
    res.message = std::string("latest frame cannot be a keyframe: ") + e.what();
  }
  return true;
}

bool RegistrationNodelet::registerKeyframes(Register::Request& req, Register::Response& res) {
  const auto source = store_->get(static_cast<int>(req.source_id));
  const auto target = store_->get(static_cast<int>(req.target_id));
  res.success = false;
  if (!source || !target) {
    res.message = "unknown keyframe id " + std::to_string(!source ? req.source_id : req.target_id) + " (" +
                  std::to_string(store_->size()) + " keyframes in store; ids come from ~add_keyframe or ~status)";
    return true;
  }
  if (!req.method.empty() && req.method != options_.registration.method) {
    res.message =
        "method '" + req.method + "' is not available in this node (front end: " + options_.registration.method + ")";
    return true;
  }
  if (req.use_initial_guess) {
    const auto& t = req.initial_guess.translation;
    const auto& q = req.initial_guess.rotation;
    const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    if (!std::isfinite(t.x) || !std::isfinite(t.y) || !std::isfinite(t.z) || !std::isfinite(norm)) {
      res.message = "initial_guess holds a NaN or infinite value";
      return true;
    }
    if (std::abs(norm - 1.0) > 1e-3) {
      res.message = "initial_guess.rotation is not a unit quaternion (norm " + std::to_string(norm) + ")";
      return true;
    }
  }
  const Eigen::Matrix4d guess = fromTransformMsg(req.initial_guess);
  cmhanet::RegistrationResult r;
  try {
    r = registrar_->align(*source->frame, *target->frame, req.use_initial_guess ? &guess : nullptr,
                          options_.registration.cross_check || options_.register_cross_check);
  } catch (const std::exception& e) {
    res.message = std::string("registration failed: ") + e.what();
    return true;
  }
  res.success = r.success;
  res.message = r.message;
  res.transform = toTransformMsg(r.T_target_source);
  for (int k = 0; k < 36; ++k) res.covariance[k] = r.covariance(k / 6, k % 6);
  res.inliers = r.inliers;
  res.inlier_ratio = static_cast<float>(r.inlier_ratio);
  res.overlap = static_cast<float>(r.overlap);
  res.confidence = r.confidence;
  fillTimings(r.timings, res.stage_names, res.stage_seconds);
  std_msgs::Header header;
  header.stamp = ros::Time(target->stamp);
  header.frame_id = "keyframe_" + std::to_string(target->id);
  res.correspondences = toCorrespondenceArray(r, header, "keyframe_" + std::to_string(source->id));
  return true;
}

void RegistrationNodelet::resetOdometry(const std::optional<Eigen::Matrix4d>& initial_pose) {
  {
    std::lock_guard<std::mutex> lock(tracker_mutex_);
    odometry_->reset();
    motion_guess_.forget();
    store_->clear();
    if (loops_) loops_->clear();
    if (initial_pose) base_odometry_.setInitialPose(*initial_pose);
  }
  {
    std::lock_guard<std::mutex> lock(global_mutex_);
    global_queue_.clear();
  }
  stamps_.reset();
  std::lock_guard<std::mutex> lock(stats_mutex_);
  last_state_ = TrackingState::Initializing;
  last_keyframe_id_ = 0;
  loop_stats_ = loops_ ? loops_->stats() : cmhanet::odometry::LoopClosureStats{};  // a loaded map stays
}

bool RegistrationNodelet::reset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  resetOdometry(options_.initial_pose);
  res.success = true;
  res.message =
      "keyframes cleared; the next frame is the new odometry origin, with " + options_.frame_id + " at initial_pose";
  return true;
}

bool RegistrationNodelet::resetOdom(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  resetOdometry(options_.initial_pose);
  NODELET_INFO("reset_odom: keyframes cleared; the next frame is the new odometry origin");
  return true;
}

bool RegistrationNodelet::resetToPose(ResetPose::Request& req, ResetPose::Response& res) {
  if (const std::string why = poseProblem(req.x, req.y, req.z, req.roll, req.pitch, req.yaw); !why.empty()) {
    res.success = false;
    res.message = "pose refused, odometry unchanged: " + why;
    return true;
  }
  resetOdometry(poseFromXyzRpy(req.x, req.y, req.z, req.roll, req.pitch, req.yaw));
  res.success = true;
  res.message = "keyframes cleared; the next frame is the new origin, with " + options_.frame_id + " at the given pose";
  return true;
}

bool RegistrationNodelet::pause(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  paused_ = true;
  NODELET_INFO("paused: frames are not tracked until ~resume");
  return true;
}

bool RegistrationNodelet::resume(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  paused_ = false;
  NODELET_INFO("resumed");
  return true;
}
}  // namespace cmhanet_ros
