#include <nav_msgs/Path.h>
#include <tf2_eigen/tf2_eigen.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>

#include "cmhanet_ros/registration_nodelet.hpp"
#include "cmhanet_ros/ros_output.hpp"

// The map: checked keyframes in the pose graph, loop closures found for each
// right after its check, in the keyframe-check thread (a search even when checks
// wait: behind, the oldest checks give way, and a closure is worth more to the
// map than a check of a step the tracker made), and what the solved graph gives:
// map -> odom on tf, ~map_path, ~loop_closures.
// The graph lives in the tracker's odom (its first camera at the origin); REP 105's
// odom is odomFromFirstCamera() times that, so map -> odom is conjugated by it.

namespace cmhanet_ros {

Eigen::Matrix4d RegistrationNodelet::odomFromFirstCamera() {
  std::lock_guard<std::mutex> lock(tracker_mutex_);  // the worker's, which ~reset may move
  return base_odometry_.odomFromFirstCamera();
}

void RegistrationNodelet::closeLoops(const GlobalRequest& request, const KeyframeCheck& check) {
  if (!check.stored || request.generation != odometry_->generation()) return;  // a reset since
  loops_->addKeyframe(check, request.stamp);
  const cmhanet::odometry::LoopSearch search = loops_->search(check.keyframe_id);
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    loop_stats_ = loops_->stats();
  }
  for (int matched : search.matched)
    NODELET_INFO("loop closed: keyframe %d revisits keyframe %d (graph solved in %.1f ms, %d closures rejected)",
                 check.keyframe_id, matched, 1000.0 * search.solve.seconds, search.solve.rejected);
  if (search.changed()) publishMap(ros::Time(request.stamp));
}

void RegistrationNodelet::publishMap(const ros::Time& stamp) {
  const Eigen::Matrix4d C = odomFromFirstCamera();
  nav_msgs::Path path;
  path.header.stamp = stamp;
  path.header.frame_id = options_.map_frame_id;
  for (const auto& [id, keyframe] : loops_->mapPoses()) {
    geometry_msgs::PoseStamped pose;
    pose.header.frame_id = options_.map_frame_id;
    pose.header.stamp = ros::Time(keyframe.stamp);  // the keyframe's camera, at its frame's stamp
    pose.pose = tf2::toMsg(Eigen::Isometry3d(C * keyframe.T_map_keyframe));
    path.poses.push_back(pose);
  }
  map_path_pub_.publish(path);
  visualization_msgs::Marker lines;
  lines.header = path.header;
  lines.ns = "loop_closures";
  lines.type = visualization_msgs::Marker::LINE_LIST;
  lines.action = visualization_msgs::Marker::ADD;
  lines.pose.orientation.w = 1.0;
  lines.scale.x = 0.01;
  lines.color.r = 1.0, lines.color.g = 0.5, lines.color.a = 1.0;
  for (const auto& closure : loops_->closures())
    for (const Eigen::Matrix4d& T : {closure.T_map_from, closure.T_map_to}) {
      const Eigen::Vector3d p = (C * T).topRightCorner<3, 1>();
      geometry_msgs::Point point;
      point.x = p.x(), point.y = p.y(), point.z = p.z();
      lines.points.push_back(point);
    }
  visualization_msgs::MarkerArray markers;
  if (lines.points.empty()) lines.action = visualization_msgs::Marker::DELETE;
  markers.markers.push_back(lines);
  loop_markers_pub_.publish(markers);
}

void RegistrationNodelet::publishMapToOdom(const ros::Time& stamp) {
  const Eigen::Matrix4d C = odomFromFirstCamera();
  geometry_msgs::TransformStamped tf;
  tf.header.stamp = stamp;
  tf.header.frame_id = options_.map_frame_id;
  tf.child_frame_id = options_.odom_frame_id;
  tf.transform = toTransformMsg(C * loops_->mapFromOdom() * C.inverse());
  tf_broadcaster_->sendTransform(tf);
}

}  // namespace cmhanet_ros
