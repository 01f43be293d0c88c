#include "cmhanet/odometry/base_frame.hpp"

#include <Eigen/Geometry>
#include <cctype>
#include <cmath>

namespace cmhanet::odometry {

BasePose BaseFrameOdometry::toBase(const OdometryUpdate& update, const Eigen::Matrix4d& T_base_camera) {
  if (update.origin) T_odom_first_camera_ = initial_ * T_base_camera;
  BasePose pose;
  pose.T_odom_camera = T_odom_first_camera_ * update.T_odom_frame;
  pose.T_odom_base = pose.T_odom_camera * T_base_camera.inverse();
  // Left perturbations in the first camera's frame, moved into odom (the right
  // factor, camera -> base, does not change them), then as the base's position
  // and orientation in odom, which is what a filter reads.
  const Covariance6 Ad_odom = adjoint(T_odom_first_camera_);
  pose.covariance = positionCovariance(pose.T_odom_base, Ad_odom * update.covariance * Ad_odom.transpose());
  if (update.twist) {
    // A body twist of the camera seen from a frame rigidly attached to it.
    const Covariance6 Ad_base = adjoint(T_base_camera);
    pose.twist = Ad_base * *update.twist;
    pose.twist_covariance = Ad_base * update.twist_covariance * Ad_base.transpose();
  }
  return pose;
}

std::string poseProblem(double x, double y, double z, double roll, double pitch, double yaw) {
  for (const double v : {x, y, z, roll, pitch, yaw})
    if (!std::isfinite(v)) return "the pose holds a NaN or infinite value";
  if (std::abs(x) > 1e6 || std::abs(y) > 1e6 || std::abs(z) > 1e6)
    return "x, y and z must be within 1e6 m of the origin";
  if (std::abs(roll) > 1e3 || std::abs(pitch) > 1e3 || std::abs(yaw) > 1e3)
    return "roll, pitch and yaw must be within 1e3 rad";
  return "";
}

std::string frameIdProblem(const std::string& frame_id) {
  if (frame_id.empty()) return "is empty";
  if (frame_id[0] == '/') return "'" + frame_id + "' starts with '/' (tf2 frame names have none)";
  if (frame_id.find("//") != std::string::npos || frame_id.back() == '/')
    return "'" + frame_id + "' has an empty segment between '/'";
  for (const char c : frame_id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == '/'))
      return "'" + frame_id + "' holds a character other than letters, digits, '_', '-', '.' and '/'";
  return "";
}

Eigen::Matrix4d poseFromXyzRpy(double x, double y, double z, double roll, double pitch, double yaw) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  T.topRightCorner<3, 1>() << x, y, z;
  return T;
}

}  // namespace cmhanet::odometry
