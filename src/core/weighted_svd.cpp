#include <Eigen/LU>
#include <Eigen/SVD>
#include <numeric>

#include "cmhanet/estimation/estimators.hpp"

namespace cmhanet {

std::optional<Eigen::Matrix4d> weightedSvd(const Correspondences& correspondences, const std::vector<int>& subset) {
  double total = 0.0;
  int weighted = 0;
  Eigen::Vector3d source_mean = Eigen::Vector3d::Zero(), target_mean = Eigen::Vector3d::Zero();
  for (int k : subset) {
    const auto& c = correspondences[k];
    if (!(c.weight > 0.f)) continue;
    total += c.weight;
    ++weighted;
    source_mean += c.weight * c.source.cast<double>();
    target_mean += c.weight * c.target.cast<double>();
  }
  if (weighted < 3 || !(total > 0.0)) return std::nullopt;
  source_mean /= total;
  target_mean /= total;

  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int k : subset) {
    const auto& c = correspondences[k];
    if (!(c.weight > 0.f)) continue;
    H += c.weight * (c.source.cast<double>() - source_mean) * (c.target.cast<double>() - target_mean).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Collinear (or coincident) points leave the rotation about their line free.
  if (!(svd.singularValues()(1) > 1e-9 * std::max(1.0, svd.singularValues()(0)))) return std::nullopt;
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;  // no reflections
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();

  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = target_mean - R * source_mean;
  return T;
}

std::optional<Eigen::Matrix4d> weightedSvd(const Correspondences& correspondences) {
  std::vector<int> all(correspondences.size());
  std::iota(all.begin(), all.end(), 0);
  return weightedSvd(correspondences, all);
}

}  // namespace cmhanet
