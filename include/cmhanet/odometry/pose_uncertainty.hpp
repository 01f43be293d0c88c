#pragma once
// Covariances and twist for the odometry message, first order on SE(3).
// Convention (the trackers' and ICP's): a pose T_a_b is perturbed on the left,
// T_a_b <- exp(xi) T_a_b with xi in frame a, and a 6x6 covariance is in ROS order
// (x, y, z, roll, pitch, yaw) of xi. ROS-free.
#include <Eigen/Core>

namespace cmhanet::odometry {

using Covariance6 = Eigen::Matrix<double, 6, 6>;

/// Adjoint of T in ROS order: a left perturbation xi in frame b, moved to
/// frame a is Ad(T_a_b) xi.
Covariance6 adjoint(const Eigen::Matrix4d& T_a_b);

/// Covariance of T_a_c = T_a_b T_b_c given that of T_a_b (in a) and of T_b_c (in b),
/// the two independent: cov_a_b + Ad(T_a_b) cov_b_c Ad(T_a_b)^T.
Covariance6 composeCovariance(const Eigen::Matrix4d& T_a_b, const Covariance6& cov_a_b, const Covariance6& cov_b_c);

/// The covariance of T_a_b's position and orientation in frame a (what a filter
/// reads from nav_msgs/Odometry: x, y, z of the position, then the rotation)
/// from that of its left perturbation: the position moves by v + w x t, so a
/// rotation's uncertainty grows the position's with the distance from a's origin.
Covariance6 positionCovariance(const Eigen::Matrix4d& T_a_b, const Covariance6& left_perturbation);

/// What a tracked step (frame to keyframe) is really off by, beyond what the
/// tracker's normal equations say: sigma^2 (J^T J)^-1 over thousands of
/// neighbouring pixels treats their residuals as independent and is far too
/// small against the ground truth. Per axis, sigma grows with the step. The
/// values are fitted on the training rooms (doc/decisions/odometry-covariance.md).
struct StepNoiseModel {
  double trans_m = 0.00375;      ///< translation sigma of a zero step, metres per axis
  double trans_per_m = 0.05625;  ///< ... plus this share of the step's length
  double trans_per_rad = 0.03;   ///< ... plus metres per radian the step turns
  double rot_rad = 0.002125;     ///< rotation sigma of a zero step, radians per axis (0.12 deg)
  double rot_per_rad = 0.125;    ///< ... plus this share of the step's angle
};

/// Diagonal covariance (ROS order) of a step T from the model.
Covariance6 stepNoise(const Eigen::Matrix4d& T_step, const StepNoiseModel& model);

/// (vx, vy, vz, wx, wy, wz) in the frame of `T_odom_now` (nav_msgs/Odometry's
/// child frame) from the motion between two poses `dt` seconds apart.
Eigen::Matrix<double, 6, 1> twistBetween(const Eigen::Matrix4d& T_odom_before, const Eigen::Matrix4d& T_odom_now,
                                         double dt);

}  // namespace cmhanet::odometry
