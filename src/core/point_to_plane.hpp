#pragma once
// The point-to-plane Gauss-Newton step shared by the k-d-tree ICP (icp.cpp) and
// the projective image-pyramid tracker (dense_tracker.cpp): residual
// r = n . (p - q), Jacobian J = [(p x n)^T, n^T] for a left-multiplied small
// motion (omega, tau). Internal to cmhanet_core.
#include <Eigen/Core>

namespace cmhanet::detail {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct NormalEquations {
  Matrix6d JtJ = Matrix6d::Zero();
  Vector6d Jtr = Vector6d::Zero();
  double sum_sq = 0.0;
  Eigen::Vector3d sum_p = Eigen::Vector3d::Zero();  // of matched source points (conditioning)
  double sum_p_sq = 0.0;
  int count = 0;

  /// One pair: p the moved source point, q its target, n the target normal.
  void add(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& n);
  /// Any other residual r with Jacobian J (same motion convention) and weight w;
  /// leaves the point sums of the conditioning alone.
  void addRow(const Vector6d& J, double r, double w);
};

/// The rigid motion of a Gauss-Newton step xi = (omega, tau).
Eigen::Matrix4d exponential(const Vector6d& xi);

/// The solved step, or empty (all NaN) when there are fewer than 6 pairs.
Vector6d solveStep(const NormalEquations& eq);
/// The step of (1 - w) `eq` + w `other` (e.g. geometric and photometric terms);
/// empty when `eq` has fewer than 6 pairs.
Vector6d solveStep(const NormalEquations& eq, const NormalEquations& other, double w);

/// Smallest over largest eigenvalue of J^T J with rotations about the matched
/// points' centroid, scaled by their RMS radius (IcpResult::conditioning).
double conditioning(const NormalEquations& eq);

/// sigma^2 (J^T J)^-1 in ROS order (x, y, z, roll, pitch, yaw); identity when singular.
Matrix6d covariance(const NormalEquations& eq);

}  // namespace cmhanet::detail
