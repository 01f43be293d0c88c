#pragma once
// Registration metrics as reported by GeoTransformer / 3DMatch benchmarks.
#include <Eigen/Core>

#include "cmhanet/features/correspondence.hpp"
#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

/// Geodesic angle between the rotations, degrees.
double rotationErrorDeg(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth);
/// Distance between the translations, metres.
double translationErrorM(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth);

/// Whether two poses differ by more than `degrees` in rotation or `metres` in translation.
bool posesApart(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b, double degrees, double metres);

/// Registration recall criteria: RR (< 15 deg, < 0.3 m) and tight (< 2 deg, < 5 cm).
bool isRegistered(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth, double max_rot_deg = 15.0,
                  double max_trans_m = 0.3);
bool isTightlyRegistered(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth);

/// Root mean square of |T_est p - T_gt p| over the given (ground-truth
/// corresponding) source points.
double correspondenceRmse(const Points& source, const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth);

/// Fraction of correspondences within `threshold` under the true transform.
double inlierRatio(const Correspondences& correspondences, const Eigen::Matrix4d& truth, double threshold = 0.1);

/// Feature-match recall: fraction of pairs whose inlier ratio exceeds `tau2`.
double featureMatchRecall(const std::vector<double>& inlier_ratios, double tau2 = 0.05);

/// Fraction of source points with a target point within `radius` after T
/// (the overlap of the benchmark pairs files: 5 cm voxels, 5 cm radius).
double overlapRatio(const Points& source, const Points& target, const Eigen::Matrix4d& T_target_source,
                    double radius = 0.05);

}  // namespace cmhanet
