#pragma once
// ROS messages -> cmhanet::RgbdFrame. Every check names the topic and field and
// says how to fix the input; failures throw cmhanet::InputError.
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include "cmhanet/geometry/rgbd_frame.hpp"

namespace cmhanet_ros {

/// Intrinsics of `info`; throws (naming `topic`) when uncalibrated (fx = 0) or
/// sized unlike `width` x `height`, the size of `image_topic`.
cmhanet::CameraIntrinsics toIntrinsics(const sensor_msgs::CameraInfo& info, int width, int height,
                                       const std::string& topic = "rgb/camera_info",
                                       const std::string& image_topic = "rgb/image");

/// The depth camera of a sensor whose depth is not registered to colour
/// (openni2 depth_registration:=false): its own camera_info and where it sits.
struct DepthCamera {
  sensor_msgs::CameraInfo info;
  Eigen::Isometry3d T_color_depth = Eigen::Isometry3d::Identity();  ///< depth-frame points -> colour frame
};

/// rgb/image (rgb8, bgr8, rgba8, bgra8, mono8) + rgb/camera_info + depth/image
/// (16UC1 / mono16 millimetres, or 32FC1 metres). Without `unregistered`, depth
/// is registered to colour (same size, same camera); with it, depth keeps its
/// own camera and the frame's points are in the depth image's frame.
cmhanet::RgbdFrame toRgbdFrame(const sensor_msgs::Image& rgb, const sensor_msgs::CameraInfo& info,
                               const sensor_msgs::Image& depth, const DepthCamera* unregistered = nullptr);

/// Same with an organized cloud (depth_image_proc) instead of the depth image:
/// its z channel is the depth of each pixel.
cmhanet::RgbdFrame toRgbdFrame(const sensor_msgs::Image& rgb, const sensor_msgs::CameraInfo& info,
                               const sensor_msgs::PointCloud2& cloud);

}  // namespace cmhanet_ros
