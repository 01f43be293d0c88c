#include "cmhanet_ros/base_frame.hpp"

#include <Eigen/Geometry>

namespace cmhanet_ros {

BasePose BaseFrameOdometry::toBase(const OdometryUpdate& update, const Eigen::Matrix4d& T_base_camera) {
  if (update.origin) T_odom_first_camera_ = initial_ * T_base_camera;
  BasePose pose;
  pose.T_odom_camera = T_odom_first_camera_ * update.T_odom_frame;
  pose.T_odom_base = pose.T_odom_camera * T_base_camera.inverse();
  // Left perturbations in the first camera's frame, moved into odom; the right
  // factor (camera -> base) does not change them.
  const Covariance6 Ad_odom = adjoint(T_odom_first_camera_);
  pose.covariance = Ad_odom * update.covariance * Ad_odom.transpose();
  if (update.twist) {
    // A body twist of the camera seen from a frame rigidly attached to it.
    const Covariance6 Ad_base = adjoint(T_base_camera);
    pose.twist = Ad_base * *update.twist;
    pose.twist_covariance = Ad_base * update.twist_covariance * Ad_base.transpose();
  }
  return pose;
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

}  // namespace cmhanet_ros
