#pragma once
// Photometric consistency of a registration: a right transform lays the source's
// colours on the same colours of the target; a transform slid along a plane-rich
// scene can fit the geometry as well and still put one surface's colour on another.
#include <Eigen/Core>

#include "cmhanet/geometry/kdtree.hpp"
#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

struct ColourAgreement {
  bool judged = false;       ///< enough pairs, and contrast on both sides
  double correlation = 0.0;  ///< Pearson correlation of the paired points' grey levels (0 when not judged)
  long pairs = 0;            ///< source points with a target point within the radius
};

/// Pairs every source point that T_target_source brings within `radius` of a
/// target point with the nearest one (`target_tree` is built on target.points) and
/// correlates their grey levels. Correlation, not difference: the two frames may
/// be exposed differently (gain and offset cancel). Not judged when either cloud
/// has no colours (a depth-only camera), fewer than `min_pairs` pairs are found, or
/// either side has no contrast (a uniform wall says nothing about where it sits).
ColourAgreement colourAgreement(const PointCloud& source, const PointCloud& target, const PointKdTree& target_tree,
                                const Eigen::Matrix4d& T_target_source, double radius, long min_pairs = 50);

}  // namespace cmhanet
