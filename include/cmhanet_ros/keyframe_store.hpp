#pragma once
// Keyframes by id, shared by the tracking worker and the service thread.
// ROS-free so that it can be tested without a roscore.
#include <Eigen/Geometry>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cmhanet/registration.hpp"

namespace cmhanet_ros {

struct Keyframe {
  int id = -1;
  double stamp = 0.0;
  std::string frame_id;
  std::shared_ptr<const cmhanet::PreparedFrame> frame;
  /// Pose in the odometry frame, when the frame was tracked.
  std::optional<Eigen::Matrix4d> T_odom_keyframe;
};

class KeyframeStore {
 public:
  /// Keeps at most `capacity` keyframes; the oldest goes first.
  explicit KeyframeStore(size_t capacity = 100) : capacity_(capacity) {}

  /// Stores a keyframe and returns its id (ids are never reused until clear()).
  int add(Keyframe keyframe);
  std::optional<Keyframe> get(int id) const;
  /// The `n` most recent keyframes that have a pose, newest first.
  std::vector<Keyframe> recentWithPose(size_t n) const;
  size_t size() const;
  void clear();

 private:
  mutable std::mutex mutex_;
  size_t capacity_;
  int next_id_ = 0;
  std::deque<Keyframe> keyframes_;
};

}  // namespace cmhanet_ros
