#pragma once
// Free-space consistency of a registration: a right transform puts the source's
// surfaces on or behind what the target camera saw; a wrong one (a plane slid or
// turned onto another) puts some of them in the space the target saw through.
#include <Eigen/Core>

#include "cmhanet/point_cloud.hpp"

namespace cmhanet {

struct FreeSpaceOptions {
  double cell = 0.02;          ///< ray-grid cell in normalised image coordinates (x/z, y/z): ~1.1 deg
  double margin = 0.05;        ///< metres in front of the target surface that still count as on it ...
  double margin_per_m = 0.03;  ///< ... plus this much per metre of depth (sensor noise grows with depth)
};

/// Of the source points (camera frame of the source) that T_target_source puts
/// in front of the target camera on a ray where the target saw a surface, the
/// fraction lying clearly in front of that surface. The target camera is the
/// origin of `target` (camera-frame points); no intrinsics are needed: rays are
/// binned on a grid of normalised coordinates, each target point filling its cell
/// and the 8 around it with its depth (the nearest wins), so gaps between sparse
/// points are not mistaken for free space. 0 when no source point can be judged.
double freeSpaceViolation(const Points& source, const Points& target, const Eigen::Matrix4d& T_target_source,
                          const FreeSpaceOptions& options = {});

}  // namespace cmhanet
