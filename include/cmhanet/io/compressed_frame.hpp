#pragma once
// An RGB-D frame as a map keeps it on disk and in memory: depth as a 16-bit PNG
// (millimetres, lossless at the sensor's resolution) and colour as a JPEG, with
// the cameras' models. About a sixth of the raw frame; decoded when a keyframe
// of a loaded map is first registered.
#include <cstdint>
#include <string>
#include <vector>

#include "cmhanet/geometry/rgbd_frame.hpp"

namespace cmhanet {

struct CompressedFrame {
  std::vector<uint8_t> depth_png;   ///< CV_16UC1, millimetres
  std::vector<uint8_t> color_jpeg;  ///< RGB; empty when the frame has no colour
  CameraIntrinsics depth_intrinsics, color_intrinsics;
  bool depth_registered_to_color = true;
  Eigen::Isometry3d T_color_depth = Eigen::Isometry3d::Identity();
  double stamp = 0.0;
  std::string frame_id;

  /// Metres (CV_32FC1) are rounded to millimetres; NaN and out-of-range depths become 0 (invalid).
  static CompressedFrame compress(const RgbdFrame& frame, int jpeg_quality = 90);
  /// Bounded decoding (decodeImage); throws InputError naming `field` when an image
  /// is not what the cameras say.
  RgbdFrame decompress(const std::string& field) const;
  size_t bytes() const { return depth_png.size() + color_jpeg.size(); }
};

}  // namespace cmhanet
