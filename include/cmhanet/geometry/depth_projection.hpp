#pragma once
// Depth image -> points in the depth camera frame, with colour per point.
#include "cmhanet/geometry/point_cloud.hpp"
#include "cmhanet/geometry/rgbd_frame.hpp"

namespace cmhanet {

struct DepthOptions {
  float depth_min = 0.1f;  ///< metres; closer pixels are invalid
  float depth_max = 4.0f;  ///< metres; farther pixels are invalid (Kinect noise grows with z^2)
  int stride = 1;          ///< use every `stride`-th pixel in both directions
};

/// Back-projects every valid depth pixel. Colours come from `frame.color` when
/// present (directly when registered, else by projecting into the colour
/// camera; points that fall outside the colour image get black).
/// Throws InputError on an empty or wrongly typed image, size mismatches, bad
/// intrinsics, or when no pixel is valid.
PointCloud depthToPoints(const RgbdFrame& frame, const DepthOptions& options = {});

/// The depth image in metres (CV_32FC1; `stride` ignored), NaN where a pixel is
/// invalid or outside [depth_min, depth_max]. The same checks as depthToPoints,
/// except that an image with no valid pixel is returned, not refused.
cv::Mat depthInMetres(const RgbdFrame& frame, const DepthOptions& options = {});

}  // namespace cmhanet
