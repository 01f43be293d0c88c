#include "cmhanet/registration/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "cmhanet/geometry/kdtree.hpp"

namespace cmhanet {

double rotationErrorDeg(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth) {
  const Eigen::Matrix3d delta = estimate.topLeftCorner<3, 3>().transpose() * truth.topLeftCorner<3, 3>();
  const double cosine = std::clamp((delta.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(cosine) * 180.0 / M_PI;
}

double translationErrorM(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth) {
  return (estimate.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm();
}

bool posesApart(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b, double degrees, double metres) {
  return rotationErrorDeg(a, b) > degrees || translationErrorM(a, b) > metres;
}

bool isRegistered(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth, double max_rot_deg,
                  double max_trans_m) {
  return rotationErrorDeg(estimate, truth) < max_rot_deg && translationErrorM(estimate, truth) < max_trans_m;
}

bool isTightlyRegistered(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth) {
  return isRegistered(estimate, truth, 2.0, 0.05);
}

double correspondenceRmse(const Points& source, const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth) {
  if (source.rows() == 0) return 0.0;
  const Points a = transformPoints(source, estimate);
  const Points b = transformPoints(source, truth);
  return std::sqrt((a - b).rowwise().squaredNorm().cast<double>().mean());
}

double inlierRatio(const Correspondences& correspondences, const Eigen::Matrix4d& truth, double threshold) {
  if (correspondences.empty()) return 0.0;
  return static_cast<double>(inlierIndices(correspondences, truth, threshold).size()) / correspondences.size();
}

double featureMatchRecall(const std::vector<double>& inlier_ratios, double tau2) {
  if (inlier_ratios.empty()) return 0.0;
  const auto hits = std::count_if(inlier_ratios.begin(), inlier_ratios.end(), [&](double r) { return r > tau2; });
  return static_cast<double>(hits) / inlier_ratios.size();
}

double overlapRatio(const Points& source, const Points& target, const Eigen::Matrix4d& T_target_source, double radius) {
  if (source.rows() == 0 || target.rows() == 0) return 0.0;
  const PointKdTree tree(target);
  const Points moved = transformPoints(source, T_target_source);
  const float r2 = static_cast<float>(radius * radius);
  long hits = 0;
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    float d2 = 0.f;
    hits += tree.nearestWithin(moved.row(i).data(), r2, d2) >= 0;
  }
  return static_cast<double>(hits) / moved.rows();
}

}  // namespace cmhanet
