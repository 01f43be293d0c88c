#include "cmhanet/geometry/planes.hpp"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "pcl_bridge.hpp"

namespace cmhanet {

std::optional<Plane> dominantPlane(const Points& points, double distance) {
  if (points.rows() < 3) return std::nullopt;
  // SACSegmentation's default (random = false) seeds its sampler with a constant.
  pcl::SACSegmentation<pcl::PointXYZ> segmentation;
  segmentation.setModelType(pcl::SACMODEL_PLANE);
  segmentation.setMethodType(pcl::SAC_RANSAC);
  segmentation.setDistanceThreshold(distance);
  segmentation.setMaxIterations(200);
  segmentation.setInputCloud(detail::toPclPoints(points));
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  segmentation.segment(inliers, coefficients);
  if (inliers.indices.empty() || coefficients.values.size() < 4) return std::nullopt;
  Plane plane;
  plane.normal = Eigen::Vector3d(coefficients.values[0], coefficients.values[1], coefficients.values[2]).normalized();
  plane.inliers.assign(inliers.indices.begin(), inliers.indices.end());
  for (int i : plane.inliers) plane.centroid += points.row(i).transpose().cast<double>();
  plane.centroid /= static_cast<double>(plane.inliers.size());
  return plane;
}

Points offDominantPlane(const Points& points, double distance) {
  const auto plane = dominantPlane(points, distance);
  return plane ? offPlane(points, *plane) : points;
}

Points offPlane(const Points& points, const Plane& plane) {
  std::vector<bool> on(points.rows(), false);
  for (int i : plane.inliers) on[i] = true;
  Points off(points.rows() - static_cast<Eigen::Index>(plane.inliers.size()), 3);
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    if (!on[i]) off.row(k++) = points.row(i);
  return off;
}

}  // namespace cmhanet
