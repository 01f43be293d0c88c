#include "cmhanet_ros/frame_conversion.hpp"

#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/image_encodings.h>

#include <cmath>
#include <cstring>

#include "cmhanet/core/errors.hpp"

namespace cmhanet_ros {

namespace enc = sensor_msgs::image_encodings;
using cmhanet::InputError;

namespace {

std::string size(uint32_t width, uint32_t height) { return std::to_string(width) + "x" + std::to_string(height); }

// Larger than any camera; keeps every product below in 64 bits far from overflow.
constexpr uint64_t kMaxSide = 1 << 15;
// Below any depth camera's size: the dense tracker halves the image four times
// after its finest stride (up to 8), and each level needs pixels left.
constexpr uint32_t kMinSide = 64;

/// Sizes, step and data length of an image message, in 64-bit arithmetic: a
/// step x height that wraps in 32 bits once let a short buffer through to
/// cv_bridge, which read past it.
void checkImageLayout(const sensor_msgs::Image& image, const std::string& topic) {
  if (image.width == 0 || image.height == 0 || image.data.empty()) throw InputError(topic, "image is empty");
  if (image.width > kMaxSide || image.height > kMaxSide)
    throw InputError(topic, "is " + size(image.width, image.height) + ", larger than any camera");
  if (image.width < kMinSide || image.height < kMinSide)
    throw InputError(topic, "is " + size(image.width, image.height) + ", smaller than " + size(kMinSide, kMinSide) +
                                " (too small to track)");
  const uint64_t channel_bytes = static_cast<uint64_t>(enc::bitDepth(image.encoding) / 8);
  const uint64_t pixel_bytes = channel_bytes * static_cast<uint64_t>(enc::numChannels(image.encoding));
  if (static_cast<uint64_t>(image.step) < image.width * pixel_bytes)
    throw InputError(topic + ".step", std::to_string(image.step) + " bytes is less than width x " +
                                          std::to_string(pixel_bytes) + " bytes per pixel");
  // Rows of 16- or 32-bit values start on a value (cv::Mat refuses any other step).
  if (image.step % channel_bytes != 0)
    throw InputError(topic + ".step", std::to_string(image.step) + " bytes is not a multiple of the " +
                                          std::to_string(channel_bytes) + " bytes of one " + image.encoding + " value");
  if (static_cast<uint64_t>(image.step) * image.height > image.data.size())
    throw InputError(topic + ".data", "holds " + std::to_string(image.data.size()) +
                                          " bytes, fewer than step x height = " +
                                          std::to_string(static_cast<uint64_t>(image.step) * image.height));
}

cv::Mat toRgb(const sensor_msgs::Image& rgb) {
  if (rgb.width == 0 || rgb.height == 0 || rgb.data.empty()) throw InputError("rgb/image", "image is empty");
  const std::string& e = rgb.encoding;
  if (e != enc::RGB8 && e != enc::BGR8 && e != enc::RGBA8 && e != enc::BGRA8 && e != enc::MONO8)
    throw InputError("rgb/image.encoding", "got '" + e +
                                               "'; expected rgb8, bgr8, rgba8, bgra8 or mono8 (a colour "
                                               "image topic such as <camera>/rgb/image_raw or color/image_raw)");
  checkImageLayout(rgb, "rgb/image");
  try {
    return cv_bridge::toCvCopy(rgb, enc::RGB8)->image;
  } catch (const std::exception& e) {  // cv_bridge::Exception, cv::Exception
    throw InputError("rgb/image", std::string("cannot convert to rgb8: ") + e.what());
  }
}

}  // namespace

cmhanet::CameraIntrinsics toIntrinsics(const sensor_msgs::CameraInfo& info, int width, int height,
                                       const std::string& topic, const std::string& image_topic) {
  for (size_t k = 0; k < info.K.size(); ++k)
    if (!std::isfinite(info.K[k]))
      throw InputError(topic + ".K", "K[" + std::to_string(k) + "] is " + std::to_string(info.K[k]) +
                                         ": intrinsics must be finite numbers");
  if (!(info.K[0] > 0.0) || !(info.K[4] > 0.0))
    throw InputError(topic + ".K", "fx = " + std::to_string(info.K[0]) + ", fy = " + std::to_string(info.K[4]) +
                                       ": both must be > 0; the camera is not calibrated (check the driver's "
                                       "camera_info_url)");
  // A focal length below a tenth of a pixel per radian or above a million pixels
  // is no lens: it would put every point at the image centre or at infinity.
  if (info.K[0] < 0.1 || info.K[4] < 0.1 || info.K[0] > 1e6 || info.K[4] > 1e6)
    throw InputError(topic + ".K", "fx = " + std::to_string(info.K[0]) + ", fy = " + std::to_string(info.K[4]) +
                                       " pixels: outside [0.1, 1e6], not a camera's focal length");
  for (size_t k = 0; k < info.D.size(); ++k)
    if (!std::isfinite(info.D[k]))
      throw InputError(topic + ".D", "D[" + std::to_string(k) + "] is " + std::to_string(info.D[k]) +
                                         ": distortion coefficients must be finite numbers");
  if (info.width != 0 && (static_cast<int>(info.width) != width || static_cast<int>(info.height) != height))
    throw InputError(topic, "is for " + size(info.width, info.height) + " but " + image_topic + " is " +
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
                               const sensor_msgs::Image& depth, const DepthCamera* unregistered) {
  if (depth.width == 0 || depth.height == 0 || depth.data.empty()) throw InputError("depth/image", "image is empty");
  const std::string& e = depth.encoding;
  if (e != enc::TYPE_16UC1 && e != enc::MONO16 && e != enc::TYPE_32FC1)
    throw InputError("depth/image.encoding", "got '" + e +
                                                 "'; expected 16UC1 (millimetres) or 32FC1 (metres): "
                                                 "subscribe to the driver's depth image, not a colourised one");
  if (!unregistered && (depth.width != rgb.width || depth.height != rgb.height))
    throw InputError("depth/image", "is " + size(depth.width, depth.height) + " but rgb/image is " +
                                        size(rgb.width, rgb.height) +
                                        ": depth must be registered to the colour camera (realsense: "
                                        "align_depth:=true; openni2: depth_registration:=true), or "
                                        "depth/camera_info and the depth -> colour transform on tf must be there");
  checkImageLayout(depth, "depth/image");

  cmhanet::RgbdFrame frame;
  frame.color = toRgb(rgb);
  try {
    frame.depth = cv_bridge::toCvCopy(depth, e == enc::MONO16 ? enc::MONO16 : e)->image;
  } catch (const std::exception& ex) {  // cv_bridge::Exception, cv::Exception
    throw InputError("depth/image", std::string("cannot convert: ") + ex.what());
  }
  frame.stamp = rgb.header.stamp.toSec();
  frame.color_intrinsics = toIntrinsics(info, static_cast<int>(rgb.width), static_cast<int>(rgb.height));
  if (unregistered) {
    // Points stay in the depth camera's frame; colour is looked up through the
    // extrinsic (depthToPoints, the network's image branch).
    frame.depth_intrinsics = toIntrinsics(unregistered->info, static_cast<int>(depth.width),
                                          static_cast<int>(depth.height), "depth/camera_info", "depth/image");
    frame.depth_registered_to_color = false;
    frame.T_color_depth = unregistered->T_color_depth;
    frame.frame_id = depth.header.frame_id;
  } else {
    frame.depth_intrinsics = frame.color_intrinsics;
    frame.depth_registered_to_color = true;
    frame.frame_id = rgb.header.frame_id;
  }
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
  const sensor_msgs::PointField* z_field = nullptr;
  for (const auto& f : cloud.fields)
    if (f.name == "z") z_field = &f;
  if (!z_field || z_field->datatype != sensor_msgs::PointField::FLOAT32)
    throw InputError("cloud.fields", "needs a float32 'z' field");
  if (cloud.is_bigendian) throw InputError("cloud.is_bigendian", "big-endian clouds are not supported");
  // The layout in 64 bits before a single read: the z field inside each point,
  // each point inside its row, every row inside the data.
  const uint64_t point_step = cloud.point_step, row_step = cloud.row_step;
  if (cloud.width > kMaxSide || cloud.height > kMaxSide || point_step > (1u << 16))
    throw InputError("cloud", "is " + size(cloud.width, cloud.height) + " with point_step " +
                                  std::to_string(point_step) + ": larger than any camera's");
  if (static_cast<uint64_t>(z_field->offset) + sizeof(float) > point_step)
    throw InputError("cloud.fields", "'z' at offset " + std::to_string(z_field->offset) +
                                         " does not fit in point_step " + std::to_string(point_step));
  if (row_step < point_step * cloud.width)
    throw InputError("cloud.row_step", std::to_string(row_step) + " is less than width x point_step");
  if (row_step * cloud.height > cloud.data.size())
    throw InputError("cloud.data",
                     "holds " + std::to_string(cloud.data.size()) +
                         " bytes, fewer than row_step x height = " + std::to_string(row_step * cloud.height));

  cmhanet::RgbdFrame frame;
  frame.color = toRgb(rgb);
  frame.depth = cv::Mat(static_cast<int>(cloud.height), static_cast<int>(cloud.width), CV_32FC1);
  for (uint32_t v = 0; v < cloud.height; ++v)
    for (uint32_t u = 0; u < cloud.width; ++u) {
      float z;
      std::memcpy(&z, &cloud.data[v * row_step + u * point_step + z_field->offset], sizeof z);
      frame.depth.at<float>(v, u) = std::isfinite(z) ? z : 0.f;
    }
  frame.depth_intrinsics = toIntrinsics(info, static_cast<int>(rgb.width), static_cast<int>(rgb.height));
  frame.color_intrinsics = frame.depth_intrinsics;
  frame.stamp = rgb.header.stamp.toSec();
  frame.frame_id = rgb.header.frame_id;
  return frame;
}

}  // namespace cmhanet_ros
