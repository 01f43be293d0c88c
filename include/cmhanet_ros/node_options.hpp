#pragma once
// Every parameter of the registration nodelet: the node's own (node_parameters.hpp)
// and the registrar's (cmhanet/registration/registration_parameters.hpp), as config/cmhanet.yaml loads them.
#include <ros/node_handle.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "cmhanet/registration/registration.hpp"
#include "cmhanet_ros/odometry.hpp"

namespace cmhanet_ros {

struct NodeOptions {
  /// The moving frame (REP 105); "" (or "none" on a command line) = the colour
  /// image's frame, for a bare camera.
  std::string frame_id = "base_link";
  double wait_for_transform_duration = 0.2;  ///< s to wait for base <- camera on tf
  bool publish_null_when_lost = false;       ///< an all-zero odom message for each lost frame (rtabmap)
  Eigen::Matrix4d initial_pose = Eigen::Matrix4d::Identity();  ///< of the base in odom at the origin
  std::string odom_frame_id = "odom";
  std::string map_frame_id = "map";  ///< parent of odom while loop closing is on
  /// A saved map's directory (~save_map): localised in at start. "" = a new map.
  std::string map_file;
  /// Another odometry's frame (rtabmap's guess_frame_id): its guess_frame -> frame_id
  /// motion predicts the tracker's, and odom -> guess_frame_id is published instead
  /// of odom -> frame_id. "" = constant velocity.
  std::string guess_frame_id;
  bool publish_tf = true;
  bool subscribe_cloud = false;         ///< organized `cloud` instead of `depth/image`
  std::string rgb_transport = "raw";    ///< raw | compressed (rgb/image/compressed)
  std::string depth_transport = "raw";  ///< raw | compressedDepth (depth/image/compressedDepth)
  /// A compressed image whose header claims more pixels is refused before decoding.
  int max_image_pixels = 8192 * 4096;
  bool approx_sync = true;
  double approx_sync_max_interval = 0.02;  ///< seconds; 0 = no limit
  int topic_queue_size = 5;
  int sync_queue_size = 10;
  std::string method = "auto";  ///< auto (cmhanet when `model` is set, else classical) | classical | cmhanet
  std::string model;            ///< CMHANet model file; "" = classical front end
  size_t max_keyframes = 100;
  /// Nice value added to the thread that checks keyframes (Linux; 0 = as the node):
  /// on a busy computer the checks, which only confirm poses already out, then give
  /// way to the frame-rate tracker and to a relocalisation (their own threads).
  int keyframe_check_nice = 5;
  double warn_period = 5.0;  ///< seconds without a synchronised frame before explaining why
  /// m in odom: the target ends of correspondence lines are drawn this far up (a z-up base).
  std::vector<double> marker_target_offset{0.0, 0.0, 0.3};
  cmhanet::RegistrationOptions registration;
  /// The ~register service cross-checks the network with the classical front end
  /// (RegistrationOptions::cross_check) whatever registration.cross_check says:
  /// a caller registering two keyframes wants the better answer and can wait for
  /// it; tracking and relocalisation keep to registration.cross_check.
  bool register_cross_check = true;
  FrameOdometryOptions odometry;
  KeyframeRegistrationOptions keyframes;
  LoopClosureOptions loops;
};

/// What loadNodeOptions refused or did not know.
struct ParameterReport {
  std::vector<std::string> problems;  ///< "name: why", each parameter kept at its default
  std::vector<std::string> unknown;   ///< names set under the private namespace that nothing reads
};

/// Reads the private parameters one by one: a value of the wrong type or out of
/// range keeps that parameter's default and is listed in `report`.
NodeOptions loadNodeOptions(const ros::NodeHandle& pnh, ParameterReport* report = nullptr);

}  // namespace cmhanet_ros
