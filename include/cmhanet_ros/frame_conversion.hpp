#pragma once
// ROS messages -> cmhanet::RgbdFrame. Every check names the topic and field and
// says how to fix the input; failures throw cmhanet::InputError.
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include "cmhanet/rgbd_frame.hpp"

namespace cmhanet_ros {

/// Intrinsics of `info`; throws when uncalibrated (fx = 0) or sized unlike `width` x `height`.
cmhanet::CameraIntrinsics toIntrinsics(const sensor_msgs::CameraInfo& info, int width, int height);

/// rgb/image (rgb8, bgr8, rgba8, bgra8, mono8) + rgb/camera_info + depth/image
/// (16UC1 / mono16 millimetres, or 32FC1 metres) registered to the colour camera.
cmhanet::RgbdFrame toRgbdFrame(const sensor_msgs::Image& rgb, const sensor_msgs::CameraInfo& info,
                               const sensor_msgs::Image& depth);

/// Same with an organized cloud (depth_image_proc) instead of the depth image:
/// its z channel is the depth of each pixel.
cmhanet::RgbdFrame toRgbdFrame(const sensor_msgs::Image& rgb, const sensor_msgs::CameraInfo& info,
                               const sensor_msgs::PointCloud2& cloud);

}  // namespace cmhanet_ros
