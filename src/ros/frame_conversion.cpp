#include "cmhanet_ros/frame_conversion.hpp"

#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>

#include "cmhanet/errors.hpp"

namespace cmhanet_ros {

namespace enc = sensor_msgs::image_encodings;
using cmhanet::InputError;

namespace {

std::string size(uint32_t width, uint32_t height) { return std::to_string(width) + "x" + std::to_string(height); }

cv::Mat toRgb(const sensor_msgs::Image& rgb) {
  if (rgb.width == 0 || rgb.height == 0 || rgb.data.empty()) throw InputError("rgb/image", "image is empty");
  const std::string& e = rgb.encoding;
  if (e != enc::RGB8 && e != enc::BGR8 && e != enc::RGBA8 && e != enc::BGRA8 && e != enc::MONO8)
    throw InputError("rgb/image.encoding", "got '" + e +
                                               "'; expected rgb8, bgr8, rgba8, bgra8 or mono8 (a colour "
                                               "image topic such as <camera>/rgb/image_raw or color/image_raw)");
  if (rgb.step * rgb.height > rgb.data.size())
    throw InputError("rgb/image.data", "holds fewer bytes than step x height");
  try {
    return cv_bridge::toCvCopy(rgb, enc::RGB8)->image;
  } catch (const cv_bridge::Exception& e) {
    throw InputError("rgb/image", std::string("cannot convert to rgb8: ") + e.what());
  }
}

}  // namespace

cmhanet::CameraIntrinsics toIntrinsics(const sensor_msgs::CameraInfo& info, int width, int height) {
  if (!(info.K[0] > 0.0) || !(info.K[4] > 0.0))
    throw InputError("rgb/camera_info.K",
                     "fx or fy is 0: the camera is not calibrated (check the driver's "
                     "camera_info_url)");
  if (info.width != 0 && (static_cast<int>(info.width) != width || static_cast<int>(info.height) != height))
    throw InputError("rgb/camera_info", "is for " + size(info.width, info.height) + " but rgb/image is " +
                                            size(width, height) + " (camera_info of another stream or resolution?)");
  cmhanet::CameraIntrinsics K;
  K.fx = info.K[0];
  K.fy = info.K[4];
  K.cx = info.K[2];
  K.cy = info.K[5];
  K.width = width;
  K.height = height;
  return K;
}

cmhanet::RgbdFrame toRgbdFrame(const sensor_msgs::Image& rgb, const sensor_msgs::CameraInfo& info,
                               const sensor_msgs::Image& depth) {
  if (depth.width == 0 || depth.height == 0 || depth.data.empty()) throw InputError("depth/image", "image is empty");
  const std::string& e = depth.encoding;
  if (e != enc::TYPE_16UC1 && e != enc::MONO16 && e != enc::TYPE_32FC1)
    throw InputError("depth/image.encoding", "got '" + e +
                                                 "'; expected 16UC1 (millimetres) or 32FC1 (metres): "
                                                 "subscribe to the driver's depth image, not a colourised one");
  if (depth.width != rgb.width || depth.height != rgb.height)
    throw InputError("depth/image", "is " + size(depth.width, depth.height) + " but rgb/image is " +
                                        size(rgb.width, rgb.height) +
                                        ": depth must be registered to the colour camera (realsense: "
                                        "align_depth:=true; openni2: depth_registration:=true)");
  if (depth.step * depth.height > depth.data.size())
    throw InputError("depth/image.data", "holds fewer bytes than step x height");

  cmhanet::RgbdFrame frame;
  frame.color = toRgb(rgb);
  try {
    frame.depth = cv_bridge::toCvCopy(depth, e == enc::MONO16 ? enc::MONO16 : e)->image;
  } catch (const cv_bridge::Exception& ex) {
    throw InputError("depth/image", std::string("cannot convert: ") + ex.what());
  }
  frame.depth_intrinsics = toIntrinsics(info, static_cast<int>(rgb.width), static_cast<int>(rgb.height));
  frame.color_intrinsics = frame.depth_intrinsics;
  frame.depth_registered_to_color = true;
  frame.stamp = rgb.header.stamp.toSec();
  frame.frame_id = rgb.header.frame_id;
  return frame;
}

cmhanet::RgbdFrame toRgbdFrame(const sensor_msgs::Image& rgb, const sensor_msgs::CameraInfo& info,
                               const sensor_msgs::PointCloud2& cloud) {
  if (cloud.width == 0 || cloud.height == 0 || cloud.data.empty()) throw InputError("cloud", "cloud is empty");
  if (cloud.height == 1)
    throw InputError("cloud",
                     "is unorganized (height 1); publish an organized cloud (depth_image_proc/point_cloud_xyz"
                     "rgb) or subscribe to depth/image instead");
  if (cloud.width != rgb.width || cloud.height != rgb.height)
    throw InputError("cloud", "is " + size(cloud.width, cloud.height) + " but rgb/image is " +
                                  size(rgb.width, rgb.height) +
                                  ": the cloud must come from depth registered to colour");
  bool has_z = false;
  for (const auto& f : cloud.fields) has_z |= f.name == "z" && f.datatype == sensor_msgs::PointField::FLOAT32;
  if (!has_z) throw InputError("cloud.fields", "needs a float32 'z' field");

  cmhanet::RgbdFrame frame;
  frame.color = toRgb(rgb);
  frame.depth = cv::Mat(static_cast<int>(cloud.height), static_cast<int>(cloud.width), CV_32FC1);
  sensor_msgs::PointCloud2ConstIterator<float> z(cloud, "z");
  for (uint32_t v = 0; v < cloud.height; ++v)
    for (uint32_t u = 0; u < cloud.width; ++u, ++z) frame.depth.at<float>(v, u) = std::isfinite(*z) ? *z : 0.f;
  frame.depth_intrinsics = toIntrinsics(info, static_cast<int>(rgb.width), static_cast<int>(rgb.height));
  frame.color_intrinsics = frame.depth_intrinsics;
  frame.stamp = rgb.header.stamp.toSec();
  frame.frame_id = rgb.header.frame_id;
  return frame;
}

}  // namespace cmhanet_ros
