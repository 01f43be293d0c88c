#pragma once
// Builders for everything the node publishes or returns, from core results.
#include <geometry_msgs/Transform.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/ColorRGBA.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Core>

#include "cmhanet/odometry/frame_odometry.hpp"
#include "cmhanet/registration/registration.hpp"
#include "cmhanet_ros/CorrespondenceArray.h"

namespace cmhanet_ros {

geometry_msgs::Transform toTransformMsg(const Eigen::Matrix4d& T);
Eigen::Matrix4d fromTransformMsg(const geometry_msgs::Transform& msg);

/// Stage names and seconds, in the parallel arrays the messages carry.
void fillTimings(const std::vector<cmhanet::StageTiming>& timings, std::vector<std::string>& names,
                 std::vector<float>& seconds);

/// The matches of `result`, in the source and target camera frames, inliers flagged.
CorrespondenceArray toCorrespondenceArray(const cmhanet::RegistrationResult& result, const std_msgs::Header& header,
                                          const std::string& source_frame_id);

/// Red (0) through yellow (0.5) to green (1); green for a non-finite value.
std_msgs::ColorRGBA weightColour(float t);

/// LINE_LIST markers in `frame_id` (the odometry frame): one line per match from the
/// source point (placed with T_odom_source) to the target point (T_odom_target, shifted
/// by `target_offset` so that lines of good matches stay visible). Inliers are wide
/// lines coloured by the rank of their weight among the inliers (weightColour: red the
/// weakest, green the strongest), outliers thin and faint grey. At most `max_lines`
/// of each, evenly over the weight ranks, so that thousands of matches do not bury
/// the cloud.
visualization_msgs::MarkerArray toCorrespondenceMarkers(const cmhanet::RegistrationResult& result,
                                                        const Eigen::Matrix4d& T_odom_source,
                                                        const Eigen::Matrix4d& T_odom_target,
                                                        const std::string& frame_id, const ros::Time& stamp,
                                                        const Eigen::Vector3d& target_offset, size_t max_lines = 400);

/// XYZRGB cloud of `cloud` moved by T into `frame_id`.
sensor_msgs::PointCloud2 toCloudMsg(const cmhanet::PointCloud& cloud, const Eigen::Matrix4d& T,
                                    const std::string& frame_id, const ros::Time& stamp);

/// The tracker's state as RegistrationStatus::state says it.
uint8_t toStatusState(cmhanet::odometry::TrackingState state);

}  // namespace cmhanet_ros
