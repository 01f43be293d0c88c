#pragma once
// rtabmap's guess_frame_id: another odometry (wheels, an IMU filter) publishes
// guess_frame -> base on tf. Its motion between two frames predicts the
// tracker's, in place of constant velocity, and the node publishes the
// correction odom -> guess_frame instead of odom -> base, so that the base
// keeps one parent on tf: odom -> guess_frame -> base. ROS-free.
#include <Eigen/Core>
#include <optional>

namespace cmhanet::odometry {

class MotionGuess {
 public:
  /// The camera's motion since the last call (previous camera <- this camera)
  /// by the guess, given this frame's base pose in the guess frame and the
  /// base <- camera extrinsic; nullopt on the first call and after forget().
  std::optional<Eigen::Matrix4d> cameraMotion(const Eigen::Matrix4d& T_guess_base,
                                              const Eigen::Matrix4d& T_base_camera);

  /// The guess is missing for a frame: the next motion would span a gap.
  void forget() { last_T_guess_camera_.reset(); }

  /// odom <- guess frame, for the base at T_odom_base (tracked) and T_guess_base (guessed).
  static Eigen::Matrix4d correction(const Eigen::Matrix4d& T_odom_base, const Eigen::Matrix4d& T_guess_base);

 private:
  std::optional<Eigen::Matrix4d> last_T_guess_camera_;
};

}  // namespace cmhanet::odometry
