#include "cmhanet_ros/tracker.hpp"

#include "cmhanet/metrics.hpp"

namespace cmhanet_ros {

std::string toString(TrackingState state) {
  switch (state) {
    case TrackingState::Initializing:
      return "INITIALIZING";
    case TrackingState::Tracking:
      return "TRACKING";
    case TrackingState::Lost:
      return "LOST";
  }
  return "UNKNOWN";
}

Tracker::Tracker(const cmhanet::Registrar& registrar, TrackerOptions options, KeyframeStore& store)
    : registrar_(registrar), options_(options), store_(store) {}

void Tracker::reset() {
  state_ = TrackingState::Initializing;
  current_ = Keyframe{};
  last_relative_.setIdentity();
}

bool Tracker::needsNewKeyframe(const Eigen::Matrix4d& T_keyframe_frame, double inlier_ratio) const {
  const double angle = cmhanet::rotationErrorDeg(T_keyframe_frame, Eigen::Matrix4d::Identity());
  const double distance = T_keyframe_frame.topRightCorner<3, 1>().norm();
  return distance > options_.keyframe_delta_trans || angle > options_.keyframe_delta_angle_deg ||
         inlier_ratio < options_.keyframe_min_inlier_ratio;
}

TrackingUpdate Tracker::track(std::shared_ptr<const cmhanet::PreparedFrame> frame, double stamp,
                              const std::string& frame_id) {
  TrackingUpdate update;
  Keyframe candidate{-1, stamp, frame_id, frame, std::nullopt};

  if (state_ == TrackingState::Initializing || !current_.frame) {
    candidate.T_odom_keyframe = Eigen::Matrix4d::Identity();
    candidate.id = store_.add(candidate);
    current_ = candidate;
    state_ = TrackingState::Tracking;
    update.state = state_;
    update.success = true;
    update.new_keyframe = true;
    update.keyframe_id = update.matched_keyframe_id = current_.id;
    update.registration.success = true;
    update.registration.message = "first frame: odometry origin";
    update.registration.overlap = 1.0;
    return update;
  }

  // The current keyframe first; when lost, the recent ones too.
  std::vector<Keyframe> targets{current_};
  if (state_ == TrackingState::Lost)
    for (const auto& k : store_.recentWithPose(options_.recovery_keyframes))
      if (k.id != current_.id) targets.push_back(k);

  for (const auto& target : targets) {
    const Eigen::Matrix4d* guess = target.id == current_.id ? &last_relative_ : nullptr;
    cmhanet::RegistrationResult result = registrar_.align(*frame, *target.frame, guess);
    update.registration = std::move(result);
    update.matched_keyframe_id = update.keyframe_id = target.id;
    update.T_odom_matched = *target.T_odom_keyframe;
    if (!update.registration.success) continue;

    current_ = target;
    state_ = TrackingState::Tracking;
    const Eigen::Matrix4d& T_kf_frame = update.registration.T_target_source;
    update.success = true;
    update.T_odom_frame = update.T_odom_matched * T_kf_frame;
    last_relative_ = T_kf_frame;
    if (needsNewKeyframe(T_kf_frame, update.registration.inlier_ratio)) {
      candidate.T_odom_keyframe = update.T_odom_frame;
      candidate.id = store_.add(candidate);
      current_ = candidate;
      last_relative_.setIdentity();
      update.new_keyframe = true;
      update.keyframe_id = current_.id;
    }
    update.state = state_;
    return update;
  }
  state_ = TrackingState::Lost;
  update.state = state_;
  update.success = false;
  update.keyframe_id = current_.id;
  return update;
}

}  // namespace cmhanet_ros
