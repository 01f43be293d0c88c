#pragma once
// One RGB-D frame as a sensor gives it: depth, colour, the cameras' models and
// where the frame came from. Nothing here depends on ROS.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace cmhanet {

/// Pinhole model of one camera (no distortion: Kinect-class depth is rectified).
struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  /// Throws InputError naming `field`.fx etc. when a value cannot be a camera.
  void validate(const std::string& field) const;

  /// From a 3x3 camera matrix K for images of width x height.
  static CameraIntrinsics fromMatrix(const Eigen::Matrix3d& K, int width, int height);
};

struct RgbdFrame {
  cv::Mat depth;  ///< CV_16UC1 millimetres or CV_32FC1 metres; 0 and NaN are invalid.
  cv::Mat color;  ///< CV_8UC3 RGB, or empty when there is no colour.
  CameraIntrinsics depth_intrinsics;
  /// True when depth is registered to colour (one pixel grid, one camera model).
  /// Otherwise colour is looked up through `color_intrinsics` and `T_color_depth`.
  bool depth_registered_to_color = true;
  CameraIntrinsics color_intrinsics;
  Eigen::Isometry3d T_color_depth = Eigen::Isometry3d::Identity();
  double stamp = 0.0;                   ///< seconds
  std::string frame_id;                 ///< camera optical frame, or the file stem for datasets
  std::optional<Eigen::Matrix4d> pose;  ///< ground-truth camera-to-world, when known
};

}  // namespace cmhanet
