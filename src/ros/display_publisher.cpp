#include "cmhanet_ros/display_publisher.hpp"

#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>

#include <Eigen/Geometry>

#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet_ros/ros_output.hpp"

namespace cmhanet_ros {

DisplayPublisher::DisplayPublisher(ros::NodeHandle& pnh, std::string odom_frame_id, size_t max_poses)
    : odom_frame_id_(std::move(odom_frame_id)), max_poses_(std::max<size_t>(max_poses, 1)) {
  path_.header.frame_id = odom_frame_id_;
  path_pub_ = pnh.advertise<nav_msgs::Path>("path", 1, true);
  keyframe_cloud_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("keyframe_cloud", 1, true);
}

void DisplayPublisher::addPose(const ros::Time& stamp, const Eigen::Matrix4d& T_odom_base) {
  geometry_msgs::PoseStamped pose;
  pose.header.stamp = stamp;
  pose.header.frame_id = odom_frame_id_;
  pose.pose = tf2::toMsg(Eigen::Isometry3d(T_odom_base));
  std::lock_guard<std::mutex> lock(mutex_);
  path_.poses.push_back(pose);
  // Drop a tenth at a time, not one per pose: erasing the front is linear.
  if (path_.poses.size() > max_poses_)
    path_.poses.erase(path_.poses.begin(), path_.poses.begin() + (path_.poses.size() - max_poses_ * 9 / 10));
  path_.header.stamp = stamp;
  // Published (latched) whether or not anyone listens yet: RViz may connect later.
  if (added_++ % kPathEvery == 0) path_pub_.publish(path_);
}

void DisplayPublisher::publishKeyframe(const cmhanet::RgbdFrame& frame, const Eigen::Matrix4d& T_odom_camera,
                                       const ros::Time& stamp) {
  cmhanet::DepthOptions options;
  options.stride = kKeyframeStride;
  keyframe_cloud_pub_.publish(toCloudMsg(cmhanet::depthToPoints(frame, options), T_odom_camera, odom_frame_id_, stamp));
}

void DisplayPublisher::reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  path_.poses.clear();
  added_ = 0;
}

}  // namespace cmhanet_ros
