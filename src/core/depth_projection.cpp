#include "cmhanet/geometry/depth_projection.hpp"

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "cmhanet/core/errors.hpp"

namespace cmhanet {

namespace {

std::string sizeText(int width, int height) { return std::to_string(width) + "x" + std::to_string(height); }

void checkFrame(const RgbdFrame& frame, const DepthOptions& options) {
  if (frame.depth.empty()) throw InputError("depth", "image is empty");
  if (frame.depth.type() != CV_16UC1 && frame.depth.type() != CV_32FC1)
    throw InputError("depth.encoding", "expected 16UC1 (millimetres) or 32FC1 (metres), got OpenCV type " +
                                           std::to_string(frame.depth.type()));
  frame.depth_intrinsics.validate("depth_intrinsics");
  if (frame.depth.cols != frame.depth_intrinsics.width || frame.depth.rows != frame.depth_intrinsics.height)
    throw InputError("depth_intrinsics", "camera model is " +
                                             sizeText(frame.depth_intrinsics.width, frame.depth_intrinsics.height) +
                                             " but the depth image is " + sizeText(frame.depth.cols, frame.depth.rows));
  if (!(options.depth_min >= 0.f) || !(options.depth_max > options.depth_min))
    throw InputError("depth_range", "need 0 <= depth_min < depth_max");
  if (options.stride < 1) throw InputError("stride", "must be >= 1");
  if (frame.color.empty()) return;
  if (frame.color.type() != CV_8UC3) throw InputError("color.encoding", "expected 8-bit, 3-channel RGB (rgb8)");
  if (frame.depth_registered_to_color) {
    if (frame.color.size() != frame.depth.size())
      throw InputError("color", "registered colour must match depth: colour is " +
                                    sizeText(frame.color.cols, frame.color.rows) + ", depth is " +
                                    sizeText(frame.depth.cols, frame.depth.rows));
  } else {
    frame.color_intrinsics.validate("color_intrinsics");
    if (frame.color.cols != frame.color_intrinsics.width || frame.color.rows != frame.color_intrinsics.height)
      throw InputError("color_intrinsics",
                       "camera model is " + sizeText(frame.color_intrinsics.width, frame.color_intrinsics.height) +
                           " but the colour image is " + sizeText(frame.color.cols, frame.color.rows));
  }
}

float depthMetres(const cv::Mat& depth, int v, int u) {
  if (depth.type() == CV_16UC1) return depth.at<uint16_t>(v, u) * 0.001f;
  return depth.at<float>(v, u);
}

}  // namespace

CameraIntrinsics CameraIntrinsics::fromMatrix(const Eigen::Matrix3d& K, int width, int height) {
  CameraIntrinsics c;
  c.fx = K(0, 0);
  c.fy = K(1, 1);
  c.cx = K(0, 2);
  c.cy = K(1, 2);
  c.width = width;
  c.height = height;
  return c;
}

void CameraIntrinsics::validate(const std::string& field) const {
  auto positive = [&](double value, const char* name) {
    if (!(value > 0.0) || !std::isfinite(value)) throw InputError(field + "." + name, "must be a finite value > 0");
  };
  positive(fx, "fx");
  positive(fy, "fy");
  if (width <= 0 || height <= 0) throw InputError(field + ".size", "width and height must be > 0");
  if (!std::isfinite(cx) || !std::isfinite(cy)) throw InputError(field + ".cx", "principal point must be finite");
}

cv::Mat depthInMetres(const RgbdFrame& frame, const DepthOptions& options) {
  checkFrame(frame, options);
  cv::Mat z(frame.depth.size(), CV_32FC1);
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) {
      const float d = depthMetres(frame.depth, v, u);
      z.at<float>(v, u) = d > 0.f && d >= options.depth_min && d <= options.depth_max
                              ? d
                              : std::numeric_limits<float>::quiet_NaN();  // drops 0 and NaN too
    }
  return z;
}

PointCloud depthToPoints(const RgbdFrame& frame, const DepthOptions& options) {
  checkFrame(frame, options);
  const auto& K = frame.depth_intrinsics;
  const bool with_color = !frame.color.empty();
  const Eigen::Matrix3f R_cd = frame.T_color_depth.rotation().cast<float>();
  const Eigen::Vector3f t_cd = frame.T_color_depth.translation().cast<float>();

  const int rows = (frame.depth.rows + options.stride - 1) / options.stride;
  const int cols = (frame.depth.cols + options.stride - 1) / options.stride;
  PointCloud cloud;
  cloud.points.resize(static_cast<Eigen::Index>(rows) * cols, 3);
  if (with_color) cloud.colors.resize(cloud.points.rows(), 3);
  Eigen::Index n = 0;
  for (int v = 0; v < frame.depth.rows; v += options.stride) {
    for (int u = 0; u < frame.depth.cols; u += options.stride) {
      const float z = depthMetres(frame.depth, v, u);
      if (!(z > 0.f && z >= options.depth_min && z <= options.depth_max)) continue;  // drops 0 and NaN too
      const Eigen::Vector3f p((u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z);
      cloud.points.row(n) = p.transpose();
      if (with_color) {
        int cu = u, cv_ = v;
        if (!frame.depth_registered_to_color) {
          const Eigen::Vector3f q = R_cd * p + t_cd;
          const auto& C = frame.color_intrinsics;
          cu = q.z() > 0 ? static_cast<int>(std::lround(C.fx * q.x() / q.z() + C.cx)) : -1;
          cv_ = q.z() > 0 ? static_cast<int>(std::lround(C.fy * q.y() / q.z() + C.cy)) : -1;
        }
        if (cu >= 0 && cv_ >= 0 && cu < frame.color.cols && cv_ < frame.color.rows) {
          const auto& rgb = frame.color.at<cv::Vec3b>(cv_, cu);
          cloud.colors.row(n) << rgb[0] / 255.f, rgb[1] / 255.f, rgb[2] / 255.f;
        } else {
          cloud.colors.row(n).setZero();
        }
      }
      ++n;
    }
  }
  if (n == 0)
    throw InputError("depth", "no valid pixel in [" + std::to_string(options.depth_min) + ", " +
                                  std::to_string(options.depth_max) + "] m (all zero, NaN or out of range)");
  cloud.points.conservativeResize(n, 3);
  if (with_color) cloud.colors.conservativeResize(n, 3);
  return cloud;
}

}  // namespace cmhanet
