#pragma once
// REP 105: the odometry is tracked in camera terms (the first camera is its
// origin, z forward); a robot wants `odom -> base_link`, with `odom` where the
// base was at the first frame (z up for a REP 103 base) or at `initial_pose`.
// This moves pose, covariance and twist from the camera onto the base, given the
// base <- camera extrinsic from tf at each frame. ROS-free.
#include <Eigen/Core>
#include <optional>
#include <string>

#include "cmhanet/odometry/frame_odometry.hpp"
#include "cmhanet/odometry/pose_uncertainty.hpp"

namespace cmhanet::odometry {

struct BasePose {
  Eigen::Matrix4d T_odom_base = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d T_odom_camera = Eigen::Matrix4d::Identity();  ///< the camera itself, for clouds
  Covariance6 covariance = Covariance6::Zero();      ///< of the base's position and orientation in odom, ROS order
  std::optional<Eigen::Matrix<double, 6, 1>> twist;  ///< in the base frame
  Covariance6 twist_covariance = Covariance6::Zero();
};

class BaseFrameOdometry {
 public:
  /// Pose of the base in odom at the next origin (the first frame after a start
  /// or reset); identity by default.
  void setInitialPose(const Eigen::Matrix4d& T_odom_base) { initial_ = T_odom_base; }

  /// `T_base_camera`: the extrinsic at this frame (identity for a bare camera).
  BasePose toBase(const OdometryUpdate& update, const Eigen::Matrix4d& T_base_camera);

  /// odom <- the first camera: what moves camera-odometry poses (keyframes) into odom.
  const Eigen::Matrix4d& odomFromFirstCamera() const { return T_odom_first_camera_; }

 private:
  Eigen::Matrix4d initial_ = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d T_odom_first_camera_ = Eigen::Matrix4d::Identity();
};

/// "" when x, y, z (m) and roll, pitch, yaw (rad) make a usable pose: finite,
/// within 1e6 m of the origin and 1e3 rad; else why not.
std::string poseProblem(double x, double y, double z, double roll, double pitch, double yaw);

/// "" when `frame_id` is a tf2 frame name (no leading '/', no spaces or empty
/// segments); else why not.
std::string frameIdProblem(const std::string& frame_id);

/// x, y, z (m), roll, pitch, yaw (rad, fixed axes) -> pose.
Eigen::Matrix4d poseFromXyzRpy(double x, double y, double z, double roll, double pitch, double yaw);

}  // namespace cmhanet::odometry
