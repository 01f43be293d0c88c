#pragma once
// Covariances and twist for the odometry message, first order on SE(3).
// Convention (the trackers' and ICP's): a pose T_a_b is perturbed on the left,
// T_a_b <- exp(xi) T_a_b with xi in frame a, and a 6x6 covariance is in ROS order
// (x, y, z, roll, pitch, yaw) of xi. ROS-free.
#include <Eigen/Core>

namespace cmhanet_ros {

using Covariance6 = Eigen::Matrix<double, 6, 6>;

/// Adjoint of T in ROS order: a left perturbation xi in frame b, moved to
/// frame a is Ad(T_a_b) xi.
Covariance6 adjoint(const Eigen::Matrix4d& T_a_b);

/// Covariance of T_a_c = T_a_b T_b_c given that of T_a_b (in a) and of T_b_c (in b),
/// the two independent: cov_a_b + Ad(T_a_b) cov_b_c Ad(T_a_b)^T.
Covariance6 composeCovariance(const Eigen::Matrix4d& T_a_b, const Covariance6& cov_a_b, const Covariance6& cov_b_c);

/// (vx, vy, vz, wx, wy, wz) in the frame of `T_odom_now` (nav_msgs/Odometry's
/// child frame) from the motion between two poses `dt` seconds apart.
Eigen::Matrix<double, 6, 1> twistBetween(const Eigen::Matrix4d& T_odom_before, const Eigen::Matrix4d& T_odom_now,
                                         double dt);

}  // namespace cmhanet_ros
