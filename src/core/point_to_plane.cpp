#include "point_to_plane.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <limits>

namespace cmhanet::detail {

void NormalEquations::add(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& n) {
  Vector6d J;
  J << p.cross(n), n;
  const double r = n.dot(p - q);
  JtJ += J * J.transpose();
  Jtr += J * r;
  sum_sq += r * r;
  sum_p += p;
  sum_p_sq += p.squaredNorm();
  ++count;
}

void NormalEquations::addRow(const Vector6d& J, double r, double w) {
  JtJ += w * J * J.transpose();
  Jtr += w * r * J;
  sum_sq += w * r * r;
  ++count;
}

Eigen::Matrix4d exponential(const Vector6d& xi) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const Eigen::Vector3d omega = xi.head<3>();
  const double angle = omega.norm();
  if (angle > 1e-12) T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
  T.topRightCorner<3, 1>() = xi.tail<3>();
  return T;
}

Vector6d solveStep(const NormalEquations& eq) {
  if (eq.count < 6) return Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  return eq.JtJ.ldlt().solve(-eq.Jtr);
}

Vector6d solveStep(const NormalEquations& eq, const NormalEquations& other, double w) {
  if (eq.count < 6) return Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Matrix6d JtJ = (1.0 - w) * eq.JtJ + w * other.JtJ;
  return JtJ.ldlt().solve(-((1.0 - w) * eq.Jtr + w * other.Jtr));
}

namespace {

// With J = [p x n; n] about the origin, moving the rotation centre to the
// centroid c and measuring rotations as arcs at the RMS radius s makes the six
// motions comparable. In those coordinates z = (s omega', tau') a step is
// xi = M z with M = [I / s, 0; S / s, I] (S = [c]x), and J^T J becomes
// H = M^T J^T J M: the blocks A = sum (p x n)(p x n)^T, B = sum (p x n) n^T and
// C = sum n n^T become (A - S B^T - B S^T + S C S^T) / s^2, (B - S C) / s and C.
struct CentredFrame {
  Matrix6d M = Matrix6d::Identity();
  Matrix6d H = Matrix6d::Zero();
};

bool centredFrame(const NormalEquations& eq, CentredFrame& out) {
  if (eq.count < 6) return false;
  const double count = static_cast<double>(eq.count);
  const Eigen::Vector3d c = eq.sum_p / count;
  const double radius_sq = eq.sum_p_sq / count - c.squaredNorm();
  if (!(radius_sq > 0.0)) return false;
  const double s = std::sqrt(radius_sq);
  Eigen::Matrix3d S;
  S << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;
  out.M.setIdentity();
  out.M.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() / s;
  out.M.bottomLeftCorner<3, 3>() = S / s;
  out.H = out.M.transpose() * eq.JtJ * out.M;
  return true;
}

}  // namespace

double conditioning(const NormalEquations& eq) {
  CentredFrame frame;
  if (!centredFrame(eq, frame)) return 0.0;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(frame.H, Eigen::EigenvaluesOnly);
  const auto& values = eigen.eigenvalues();  // ascending
  return values(5) > 0.0 ? std::max(0.0, values(0)) / values(5) : 0.0;
}

Matrix6d covariance(const NormalEquations& eq) {
  Matrix6d out = Matrix6d::Identity();
  if (eq.count <= 6) return out;
  const Eigen::FullPivLU<Matrix6d> lu(eq.JtJ);
  if (!lu.isInvertible()) return out;
  const Matrix6d cov = eq.sum_sq / (eq.count - 6) * lu.inverse();  // order (omega, tau)
  // ROS order: translation first, then rotation.
  out.topLeftCorner<3, 3>() = cov.bottomRightCorner<3, 3>();
  out.bottomRightCorner<3, 3>() = cov.topLeftCorner<3, 3>();
  out.topRightCorner<3, 3>() = cov.bottomLeftCorner<3, 3>();
  out.bottomLeftCorner<3, 3>() = cov.topRightCorner<3, 3>();
  return out;
}

}  // namespace cmhanet::detail
