#pragma once
// What RViz shows beside tf and odom: the trajectory (nav_msgs/Path of every
// published pose) and the newest keyframe's coloured cloud. Both latched, so a
// display opened late, or a screenshot taken after a bag has ended, still sees
// them (so they are built even before anyone subscribes: a keyframe cloud is a
// few ms at keyframe rate, in the global front end's thread). Thread-safe: poses come from
// the tracker's thread, keyframes from the global front end's, resets from a
// service.
#include <nav_msgs/Path.h>
#include <ros/ros.h>

#include <Eigen/Core>
#include <mutex>
#include <string>

#include "cmhanet/geometry/rgbd_frame.hpp"

namespace cmhanet_ros {

class DisplayPublisher {
 public:
  /// Advertises `~path` and `~keyframe_cloud` on `pnh`, in `odom_frame_id`.
  /// The path keeps the newest `max_poses` poses (the oldest go first).
  DisplayPublisher(ros::NodeHandle& pnh, std::string odom_frame_id, size_t max_poses = 10000);

  /// One published pose of the moving frame. The path goes out with every
  /// `kPathEvery`-th pose (a 30 Hz stream gives 6 path updates a second).
  void addPose(const ros::Time& stamp, const Eigen::Matrix4d& T_odom_base);

  /// The keyframe's points at half resolution, coloured, placed with T_odom_camera.
  void publishKeyframe(const cmhanet::RgbdFrame& frame, const Eigen::Matrix4d& T_odom_camera, const ros::Time& stamp);

  /// After ~reset: the old trajectory no longer belongs to this odom frame.
  void reset();

  static constexpr size_t kPathEvery = 5;
  static constexpr int kKeyframeStride = 2;

 private:
  std::string odom_frame_id_;
  size_t max_poses_;
  std::mutex mutex_;
  nav_msgs::Path path_;
  size_t added_ = 0;
  ros::Publisher path_pub_, keyframe_cloud_pub_;
};

}  // namespace cmhanet_ros
