#pragma once
// Keyframes by id, shared by the tracking worker and the service thread.
// ROS-free so that it can be tested without a roscore.
#include <Eigen/Geometry>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cmhanet/features/appearance.hpp"
#include "cmhanet/io/compressed_frame.hpp"
#include "cmhanet/registration/registration.hpp"

namespace cmhanet::odometry {

struct Keyframe {
  int id = -1;
  double stamp = 0.0;
  std::string frame_id;
  std::shared_ptr<const cmhanet::PreparedFrame> frame;
  /// Pose in the odometry frame, when the frame was tracked.
  std::optional<Eigen::Matrix4d> T_odom_keyframe;
  /// The frame itself, compressed, and its appearance: kept when a map may be
  /// saved (loop closing), null and empty otherwise.
  std::shared_ptr<const cmhanet::CompressedFrame> source;
  cmhanet::AppearanceDescriptor appearance;

  /// Compresses `raw` into source and describes its appearance (about 10 ms).
  void keepSource(const cmhanet::RgbdFrame& raw);
};

class KeyframeStore {
 public:
  /// How a keyframe is kept once a newer one comes (Registrar::forStorage: the
  /// newest keeps the network's frame memory for its next match, ~10 MB; the
  /// others are matched less often and rebuild it then).
  using Older = std::function<std::shared_ptr<const cmhanet::PreparedFrame>(
      const std::shared_ptr<const cmhanet::PreparedFrame>&)>;

  /// Keeps at most `capacity` keyframes; the oldest goes first.
  explicit KeyframeStore(size_t capacity = 100, Older older = {}) : capacity_(capacity), older_(std::move(older)) {}

  /// Stores a keyframe and returns its id (ids are never reused until clear()). A
  /// keyframe whose id came from reserveId() keeps it.
  int add(Keyframe keyframe);
  /// An id for a keyframe that is added later (the tracker names keyframes at
  /// once; the global thread prepares and stores them).
  int reserveId();
  std::optional<Keyframe> get(int id) const;
  /// Up to `n` keyframes with a pose, nearest to `T_odom` first (distance, then
  /// angle at 0.1 m per 10 degrees); n = 0: all of them.
  std::vector<Keyframe> nearestWithPose(const Eigen::Matrix4d& T_odom, size_t n) const;
  size_t size() const;
  void clear();

 private:
  mutable std::mutex mutex_;
  size_t capacity_;
  Older older_;
  int next_id_ = 0;
  std::deque<Keyframe> keyframes_;
};

}  // namespace cmhanet::odometry
