#pragma once
// Free-space consistency of a registration: a right transform puts the source's
// surfaces on or behind what the target camera saw; a wrong one (a plane slid or
// turned onto another) puts some of them in the space the target saw through.
#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>

#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

struct FreeSpaceOptions {
  double cell = 0.02;          ///< ray-grid cell in normalised image coordinates (x/z, y/z): ~1.1 deg
  double margin = 0.05;        ///< metres in front of the target surface that still count as on it ...
  double margin_per_m = 0.03;  ///< ... plus this much per metre of depth (sensor noise grows with depth)
};

/// What a camera saw along each ray: the nearest surface per cell of a grid of
/// normalised image coordinates, each camera-frame point filling its cell and the
/// 8 around it (the nearest wins), so gaps between sparse points are not mistaken
/// for free space. Build it once per frame and ask it about any number of points.
class FreeSpaceGrid {
 public:
  enum class Verdict { Unjudged, Behind, InFront };

  explicit FreeSpaceGrid(const Points& seen, const FreeSpaceOptions& options = {});

  /// Where `p` (in the seeing camera's frame) lies: on a ray with no seen surface
  /// or behind the camera (Unjudged), on or behind the seen surface (Behind), or
  /// clearly in front of it, in space the camera saw through (InFront).
  Verdict judge(const Eigen::Vector3f& p) const;

 private:
  FreeSpaceOptions options_;
  std::unordered_map<uint64_t, float> nearest_;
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
