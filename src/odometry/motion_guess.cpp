#include "cmhanet/odometry/motion_guess.hpp"

#include <Eigen/LU>

namespace cmhanet::odometry {

std::optional<Eigen::Matrix4d> MotionGuess::cameraMotion(const Eigen::Matrix4d& T_guess_base,
                                                         const Eigen::Matrix4d& T_base_camera) {
  const Eigen::Matrix4d T_guess_camera = T_guess_base * T_base_camera;
  std::optional<Eigen::Matrix4d> motion;
  if (last_T_guess_camera_) motion = Eigen::Matrix4d(last_T_guess_camera_->inverse() * T_guess_camera);
  last_T_guess_camera_ = T_guess_camera;
  return motion;
}

Eigen::Matrix4d MotionGuess::correction(const Eigen::Matrix4d& T_odom_base, const Eigen::Matrix4d& T_guess_base) {
  return T_odom_base * T_guess_base.inverse();
}

}  // namespace cmhanet::odometry
