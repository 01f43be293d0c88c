#pragma once
// The dominant plane of a cloud (a floor, a wall) and what lies off it. A wrong
// registration of a plane-rich scene can lay one plane on the other and slide
// or turn along it: the plane then explains most of the overlap, and only the
// structure off it shows the error.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< of the inliers
  std::vector<int> inliers;                            ///< rows within the distance
};

/// The plane with the most points within `distance` metres (PCL's RANSAC plane
/// model, fixed seed: the same cloud always gives the same plane). Nothing when
/// the cloud has fewer than 3 points.
std::optional<Plane> dominantPlane(const Points& points, double distance = 0.02);

/// The rows of `points` that are not inliers of `plane` (found on these points).
Points offPlane(const Points& points, const Plane& plane);

/// The rows of `points` that are not inliers of its dominant plane.
Points offDominantPlane(const Points& points, double distance = 0.02);

}  // namespace cmhanet
