#include "cmhanet/icp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "cmhanet/errors.hpp"
#include "cmhanet/kdtree.hpp"

namespace cmhanet {

namespace {

Eigen::Matrix4d exponential(const Eigen::Matrix<double, 6, 1>& xi) {  // xi = (omega, tau)
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const Eigen::Vector3d omega = xi.head<3>();
  const double angle = omega.norm();
  if (angle > 1e-12) T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
  T.topRightCorner<3, 1>() = xi.tail<3>();
  return T;
}

struct NormalEquations {
  Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> Jtr = Eigen::Matrix<double, 6, 1>::Zero();
  double sum_sq = 0.0;
  Eigen::Vector3d sum_p = Eigen::Vector3d::Zero();  // of matched source points (conditioning)
  double sum_p_sq = 0.0;
  int count = 0;
};

// Point-to-plane normal equations about the current pose: r = n . (p - q),
// J = [ (p x n)^T, n^T ] for a left-multiplied small motion (omega, tau).
NormalEquations linearise(const Points& source, const PointCloud& target, const PointKdTree& tree,
                          const Eigen::Matrix4d& T, float max_sq) {
  const Points moved = transformPoints(source, T);
  std::vector<int> match(moved.rows(), -1);
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    float d2 = 0.f;
    const int j = tree.nearest(moved.row(i).data(), d2);
    if (d2 <= max_sq) match[i] = j;
  }
  NormalEquations eq;
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    if (match[i] < 0) continue;
    const Eigen::Vector3d p = moved.row(i).transpose().cast<double>();
    const Eigen::Vector3d q = target.points.row(match[i]).transpose().cast<double>();
    const Eigen::Vector3d n = target.normals.row(match[i]).transpose().cast<double>();
    Eigen::Matrix<double, 6, 1> J;
    J << p.cross(n), n;
    const double r = n.dot(p - q);
    eq.JtJ += J * J.transpose();
    eq.Jtr += J * r;
    eq.sum_sq += r * r;
    eq.sum_p += p;
    eq.sum_p_sq += p.squaredNorm();
    ++eq.count;
  }
  return eq;
}

// IcpResult::conditioning from the normal equations alone. With J = [p x n; n]
// about the origin, moving the rotation centre to the centroid c replaces p x n
// by p x n - S n (S = [c]x): the blocks A = sum (p x n)(p x n)^T, B = sum (p x n) n^T
// and C = sum n n^T of J^T J become A - S B^T - B S^T + S C S^T and B - S C.
double conditioning(const NormalEquations& eq) {
  if (eq.count < 6) return 0.0;
  const double count = static_cast<double>(eq.count);
  const Eigen::Vector3d c = eq.sum_p / count;
  const double radius_sq = eq.sum_p_sq / count - c.squaredNorm();
  if (!(radius_sq > 0.0)) return 0.0;
  Eigen::Matrix3d S;
  S << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;
  const Eigen::Matrix3d A = eq.JtJ.topLeftCorner<3, 3>(), B = eq.JtJ.topRightCorner<3, 3>(),
                        C = eq.JtJ.bottomRightCorner<3, 3>();
  Eigen::Matrix<double, 6, 6> H;
  H.topLeftCorner<3, 3>() = (A - S * B.transpose() - B * S.transpose() + S * C * S.transpose()) / radius_sq;
  H.topRightCorner<3, 3>() = (B - S * C) / std::sqrt(radius_sq);
  H.bottomLeftCorner<3, 3>() = H.topRightCorner<3, 3>().transpose();
  H.bottomRightCorner<3, 3>() = C;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(H, Eigen::EigenvaluesOnly);
  const auto& values = eigen.eigenvalues();  // ascending
  return values(5) > 0.0 ? std::max(0.0, values(0)) / values(5) : 0.0;
}

}  // namespace

IcpResult pointToPlaneIcp(const Points& source, const PointCloud& target, const Eigen::Matrix4d& initial,
                          const IcpOptions& options) {
  if (source.rows() == 0) throw InputError("source", "cloud is empty");
  if (target.empty()) throw InputError("target", "cloud is empty");
  if (!target.hasNormals()) throw InputError("target.normals", "point-to-plane ICP needs target normals");
  const PointKdTree tree(target.points);
  const float max_sq = static_cast<float>(options.max_correspondence_distance * options.max_correspondence_distance);

  IcpResult result;
  result.T_target_source = initial;
  NormalEquations eq;
  for (int it = 0; it < options.max_iterations; ++it) {
    eq = linearise(source, target, tree, result.T_target_source, max_sq);
    result.iterations = it + 1;
    if (eq.count < 6) break;
    const Eigen::Matrix<double, 6, 1> xi = eq.JtJ.ldlt().solve(-eq.Jtr);
    if (!xi.allFinite()) break;
    result.T_target_source = exponential(xi) * result.T_target_source;
    if (xi.head<3>().norm() < options.convergence_rotation && xi.tail<3>().norm() < options.convergence_translation) {
      result.converged = true;
      break;
    }
  }
  // Statistics and covariance at the final pose.
  eq = linearise(source, target, tree, result.T_target_source, max_sq);
  result.correspondences = eq.count;
  result.fitness = static_cast<double>(eq.count) / static_cast<double>(source.rows());
  if (eq.count > 6) {
    result.rmse = std::sqrt(eq.sum_sq / eq.count);
    result.conditioning = conditioning(eq);
    const double sigma_sq = eq.sum_sq / (eq.count - 6);
    const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(eq.JtJ);
    if (lu.isInvertible()) {
      const Eigen::Matrix<double, 6, 6> cov = sigma_sq * lu.inverse();  // order (omega, tau)
      // ROS order: translation first, then rotation.
      result.covariance.topLeftCorner<3, 3>() = cov.bottomRightCorner<3, 3>();
      result.covariance.bottomRightCorner<3, 3>() = cov.topLeftCorner<3, 3>();
      result.covariance.topRightCorner<3, 3>() = cov.bottomLeftCorner<3, 3>();
      result.covariance.bottomLeftCorner<3, 3>() = cov.topRightCorner<3, 3>();
    }
  } else {
    result.converged = false;
  }
  return result;
}

}  // namespace cmhanet
