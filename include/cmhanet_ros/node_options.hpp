#pragma once
// Every parameter of the registration nodelet (documented in config/cmhanet.yaml).
#include <ros/node_handle.h>

#include <Eigen/Core>
#include <string>

#include "cmhanet/registration.hpp"
#include "cmhanet_ros/frame_odometry.hpp"
#include "cmhanet_ros/keyframe_registration.hpp"

namespace cmhanet_ros {

struct NodeOptions {
  std::string frame_id = "base_link";  ///< the moving frame (REP 105); "" = the colour image's frame (a bare camera)
  double wait_for_transform_duration = 0.2;  ///< s to wait for base <- camera on tf
  bool publish_null_when_lost = false;       ///< an all-zero odom message for each lost frame (rtabmap)
  Eigen::Matrix4d initial_pose = Eigen::Matrix4d::Identity();  ///< of the base in odom at the origin
  std::string odom_frame_id = "odom";
  /// Another odometry's frame (rtabmap's guess_frame_id): its guess_frame -> frame_id
  /// motion predicts the tracker's, and odom -> guess_frame_id is published instead
  /// of odom -> frame_id. "" = constant velocity.
  std::string guess_frame_id;
  bool publish_tf = true;
  bool subscribe_cloud = false;         ///< organized `cloud` instead of `depth/image`
  std::string rgb_transport = "raw";    ///< raw | compressed (rgb/image/compressed)
  std::string depth_transport = "raw";  ///< raw | compressedDepth (depth/image/compressedDepth)
  bool approx_sync = true;
  double approx_sync_max_interval = 0.02;  ///< seconds; 0 = no limit
  int topic_queue_size = 5;
  int sync_queue_size = 10;
  std::string model;  ///< CMHANet model file; "" = classical front end
  size_t max_keyframes = 100;
  /// Nice value added to the thread that checks keyframes (Linux; 0 = as the node):
  /// on a busy computer the checks, which only confirm poses already out, then give
  /// way to the frame-rate tracker and to a relocalisation (their own threads).
  int keyframe_check_nice = 5;
  double warn_period = 5.0;  ///< seconds without a synchronised frame before explaining why
  std::vector<double> marker_target_offset{0.0, 0.0, 0.0};
  cmhanet::RegistrationOptions registration;
  /// The ~register service cross-checks the network with the classical front end
  /// (RegistrationOptions::cross_check) whatever registration.cross_check says:
  /// a caller registering two keyframes wants the better answer and can wait for
  /// it; tracking and relocalisation keep to registration.cross_check.
  bool register_cross_check = true;
  FrameOdometryOptions odometry;
  KeyframeRegistrationOptions keyframes;
};

/// Reads the private parameters; throws cmhanet::InputError on values that cannot work.
NodeOptions loadNodeOptions(const ros::NodeHandle& pnh);

}  // namespace cmhanet_ros
