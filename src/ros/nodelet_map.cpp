#include <nav_msgs/Path.h>
#include <tf2_eigen/tf2_eigen.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/odometry/map_archive.hpp"
#include "cmhanet_ros/registration_nodelet.hpp"
#include "cmhanet_ros/ros_output.hpp"

// The map: checked keyframes in the pose graph, loop closures found for each
// right after its check, in the keyframe-check thread (a search even when checks
// wait: behind, the oldest checks give way, and a closure is worth more to the
// map than a check of a step the tracker made), and what the solved graph gives:
// map -> odom on tf, ~map_path, ~loop_closures. A saved map (map_file,
// ~load_map) is one the session localises in before map -> odom goes out.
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
  const cmhanet::odometry::LoopClosureStats stats = loops_->stats();
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    loop_stats_ = stats;
  }
  if (search.localised) {
    NODELET_INFO("localised in the loaded map: keyframe %d registered to its keyframe %d (%d registrations tried)",
                 stats.localised_keyframe, stats.localised_in, stats.localisation_attempts);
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

bool RegistrationNodelet::loadMapFile(const std::string& path, std::string& message, uint32_t& keyframes) {
  bool loaded = false;
  if (!loops_) {
    message = "map " + path + " not loaded: loop_closure is off (a map is localised in by the loop closing)";
  } else if (path.empty()) {
    message = "no map to load: neither path nor map_file is set";
  } else {
    try {
      const cmhanet::odometry::SavedMap map =
          cmhanet::odometry::loadMap(path, cmhanet::odometry::modelHashOf(*registrar_));
      loops_->loadMap(map);
      keyframes = static_cast<uint32_t>(map.keyframes.size());
      message = "loaded the map " + path + " (" + std::to_string(keyframes) + " keyframes, " +
                std::to_string(map.edges.size()) + " edges); map -> odom waits until a keyframe is localised in it";
      loaded = true;
    } catch (const std::exception& e) {  // InputError naming the field, or the file system's
      message = "map not loaded, the node goes on without it: " + std::string(e.what());
    }
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  map_problem_ = loaded ? "" : message;
  if (loops_) loop_stats_ = loops_->stats();
  return loaded;
}

bool RegistrationNodelet::loadMapService(MapFile::Request& req, MapFile::Response& res) {
  res.success = loadMapFile(req.path.empty() ? options_.map_file : req.path, res.message, res.keyframes);
  if (res.success) {
    NODELET_INFO("%s", res.message.c_str());
    publishMap(ros::Time::now());
  }
  return true;
}

bool RegistrationNodelet::saveMapService(MapFile::Request& req, MapFile::Response& res) {
  const std::string path = req.path.empty() ? options_.map_file : req.path;
  res.success = false;
  if (!loops_) {
    res.message = "no map to save: loop_closure is off";
    return true;
  }
  if (path.empty()) {
    res.message = "no directory to save to: give path, or set map_file";
    return true;
  }
  try {
    const cmhanet::odometry::SavedMap map = loops_->exportMap(cmhanet::odometry::modelHashOf(*registrar_));
    cmhanet::odometry::saveMap(map, path);
    res.keyframes = static_cast<uint32_t>(map.keyframes.size());
    res.success = true;
    res.message = "saved " + std::to_string(res.keyframes) + " keyframes and " + std::to_string(map.edges.size()) +
                  " edges to " + path;
    NODELET_INFO("%s", res.message.c_str());
  } catch (const std::exception& e) {
    res.message = "map not saved: " + std::string(e.what());
  }
  return true;
}

}  // namespace cmhanet_ros
