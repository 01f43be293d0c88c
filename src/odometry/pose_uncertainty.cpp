#include "cmhanet/odometry/pose_uncertainty.hpp"

#include <Eigen/Geometry>

namespace cmhanet::odometry {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace

Covariance6 adjoint(const Eigen::Matrix4d& T_a_b) {
  // exp(xi_a) T = T exp(xi_b) with xi = (translation, rotation):
  // rotation R w_b, translation R v_b + t x (R w_b).
  const Eigen::Matrix3d R = T_a_b.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_a_b.topRightCorner<3, 1>();
  Covariance6 Ad = Covariance6::Zero();
  Ad.topLeftCorner<3, 3>() = R;
  Ad.topRightCorner<3, 3>() = skew(t) * R;
  Ad.bottomRightCorner<3, 3>() = R;
  return Ad;
}

Covariance6 positionCovariance(const Eigen::Matrix4d& T_a_b, const Covariance6& left_perturbation) {
  Covariance6 J = Covariance6::Identity();
  J.topRightCorner<3, 3>() = -skew(T_a_b.topRightCorner<3, 1>());
  return J * left_perturbation * J.transpose();
}

Covariance6 composeCovariance(const Eigen::Matrix4d& T_a_b, const Covariance6& cov_a_b, const Covariance6& cov_b_c) {
  const Covariance6 Ad = adjoint(T_a_b);
  return cov_a_b + Ad * cov_b_c * Ad.transpose();
}

Covariance6 stepNoise(const Eigen::Matrix4d& T_step, const StepNoiseModel& model) {
  const double length = T_step.topRightCorner<3, 1>().norm();
  const double angle = Eigen::AngleAxisd(Eigen::Matrix3d(T_step.topLeftCorner<3, 3>())).angle();
  const double sigma_t = model.trans_m + model.trans_per_m * length + model.trans_per_rad * angle;
  const double sigma_r = model.rot_rad + model.rot_per_rad * angle;
  Covariance6 cov = Covariance6::Zero();
  cov.diagonal() << sigma_t * sigma_t, sigma_t * sigma_t, sigma_t * sigma_t, sigma_r * sigma_r, sigma_r * sigma_r,
      sigma_r * sigma_r;
  return cov;
}

Eigen::Matrix<double, 6, 1> twistBetween(const Eigen::Matrix4d& T_odom_before, const Eigen::Matrix4d& T_odom_now,
                                         double dt) {
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();
  if (!(dt > 0.0)) return twist;
  // The motion seen from the current frame: T_now_before maps before into now;
  // the camera moved by its inverse, expressed in the current frame's axes.
  const Eigen::Matrix4d T_before_now = T_odom_before.inverse() * T_odom_now;
  const Eigen::Matrix3d R_now_before = T_before_now.topLeftCorner<3, 3>().transpose();
  twist.head<3>() = R_now_before * T_before_now.topRightCorner<3, 1>() / dt;
  const Eigen::AngleAxisd rotation(Eigen::Matrix3d(T_before_now.topLeftCorner<3, 3>()));
  twist.tail<3>() = R_now_before * (rotation.angle() * rotation.axis()) / dt;
  return twist;
}

}  // namespace cmhanet::odometry
