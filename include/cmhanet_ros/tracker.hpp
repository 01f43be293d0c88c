#pragma once
// Frame-to-keyframe tracking: keyframe policy, LOST state and recovery.
// ROS-free: the nodelet feeds it prepared frames and publishes what it returns.
#include <Eigen/Core>
#include <memory>
#include <string>

#include "cmhanet/registration.hpp"
#include "cmhanet_ros/keyframe_store.hpp"

namespace cmhanet_ros {

enum class TrackingState { Initializing, Tracking, Lost };
std::string toString(TrackingState state);

struct TrackerOptions {
  double keyframe_delta_trans = 0.10;      ///< metres from the keyframe before a new one is taken
  double keyframe_delta_angle_deg = 10.0;  ///< degrees from the keyframe before a new one is taken
  double keyframe_min_inlier_ratio = 0.3;  ///< a weaker match than this also makes a new keyframe
  size_t recovery_keyframes = 5;           ///< when lost, try this many recent keyframes
};

struct TrackingUpdate {
  TrackingState state = TrackingState::Initializing;
  bool success = false;
  bool new_keyframe = false;
  int keyframe_id = -1;                                          ///< the current keyframe after this update
  int matched_keyframe_id = -1;                                  ///< the keyframe the frame was registered to
  Eigen::Matrix4d T_odom_frame = Eigen::Matrix4d::Identity();    ///< valid when success
  Eigen::Matrix4d T_odom_matched = Eigen::Matrix4d::Identity();  ///< pose of the matched keyframe
  cmhanet::RegistrationResult registration;                      ///< T_target_source = matched keyframe <- frame
};

class Tracker {
 public:
  Tracker(const cmhanet::Registrar& registrar, TrackerOptions options, KeyframeStore& store);

  /// Registers `frame` to the current keyframe (first frame: becomes keyframe
  /// 0 at the odometry origin). On failure the state is LOST and the recent
  /// keyframes are tried in turn; no pose is reported until one succeeds.
  TrackingUpdate track(std::shared_ptr<const cmhanet::PreparedFrame> frame, double stamp, const std::string& frame_id);

  /// Forgets the keyframe and the pose (the store is cleared by its owner).
  void reset();

  TrackingState state() const { return state_; }
  int currentKeyframeId() const { return current_.id; }

 private:
  bool needsNewKeyframe(const Eigen::Matrix4d& T_keyframe_frame, double inlier_ratio) const;

  const cmhanet::Registrar& registrar_;
  TrackerOptions options_;
  KeyframeStore& store_;
  TrackingState state_ = TrackingState::Initializing;
  Keyframe current_;
  Eigen::Matrix4d last_relative_ = Eigen::Matrix4d::Identity();  ///< motion prior: keyframe <- last frame
};

}  // namespace cmhanet_ros
