#include "cmhanet_ros/ros_output.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl_conversions/pcl_conversions.h>
#include <tf2_eigen/tf2_eigen.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "cmhanet_ros/RegistrationStatus.h"

namespace cmhanet_ros {

geometry_msgs::Transform toTransformMsg(const Eigen::Matrix4d& T) {
  return tf2::eigenToTransform(Eigen::Isometry3d(T)).transform;
}

Eigen::Matrix4d fromTransformMsg(const geometry_msgs::Transform& msg) {
  geometry_msgs::Transform unit = msg;
  auto& q = unit.rotation;
  // An all-zero quaternion (a message left at its defaults) means "no rotation";
  // any other is normalised, as tf2 does on insertion.
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (norm < 1e-9) {
    q.x = q.y = q.z = 0.0;
    q.w = 1.0;
  } else {
    q.x /= norm, q.y /= norm, q.z /= norm, q.w /= norm;
  }
  return tf2::transformToEigen(unit).matrix();
}

void fillTimings(const std::vector<cmhanet::StageTiming>& timings, std::vector<std::string>& names,
                 std::vector<float>& seconds) {
  names.clear();
  seconds.clear();
  for (const auto& t : timings) {
    names.push_back(t.stage);
    seconds.push_back(static_cast<float>(t.seconds));
  }
}

namespace {

geometry_msgs::Point toPoint(const Eigen::Vector3d& p) {
  geometry_msgs::Point msg;
  msg.x = p.x();
  msg.y = p.y();
  msg.z = p.z();
  return msg;
}

std::vector<bool> inlierMask(const cmhanet::RegistrationResult& result) {
  std::vector<bool> mask(result.correspondences.size(), false);
  for (int k : result.inlier_indices) mask[k] = true;
  return mask;
}

}  // namespace

CorrespondenceArray toCorrespondenceArray(const cmhanet::RegistrationResult& result, const std_msgs::Header& header,
                                          const std::string& source_frame_id) {
  CorrespondenceArray msg;
  msg.header = header;
  msg.source_frame_id = source_frame_id;
  const auto inlier = inlierMask(result);
  msg.correspondences.reserve(result.correspondences.size());
  for (size_t k = 0; k < result.correspondences.size(); ++k) {
    const auto& c = result.correspondences[k];
    Correspondence m;
    m.source = toPoint(c.source.cast<double>());
    m.target = toPoint(c.target.cast<double>());
    m.weight = c.weight;
    m.group = c.group;
    m.inlier = inlier[k];
    msg.correspondences.push_back(m);
  }
  return msg;
}

std_msgs::ColorRGBA weightColour(float t) {
  t = std::isfinite(t) ? std::clamp(t, 0.f, 1.f) : 1.f;
  std_msgs::ColorRGBA c;
  c.r = t < 0.5f ? 1.f : 2.f * (1.f - t);
  c.g = t < 0.5f ? 2.f * t : 1.f;
  c.b = 0.f;
  c.a = 1.f;
  return c;
}

visualization_msgs::MarkerArray toCorrespondenceMarkers(const cmhanet::RegistrationResult& result,
                                                        const Eigen::Matrix4d& T_odom_source,
                                                        const Eigen::Matrix4d& T_odom_target,
                                                        const std::string& frame_id, const ros::Time& stamp,
                                                        const Eigen::Vector3d& target_offset, size_t max_lines) {
  visualization_msgs::MarkerArray markers;
  const auto inlier = inlierMask(result);
  for (const bool inliers : {true, false}) {
    std::vector<size_t> shown;
    for (size_t k = 0; k < result.correspondences.size(); ++k)
      if (inlier[k] == inliers) shown.push_back(k);
    // Weakest first: the colour is the weight's rank (network scores bunch up
    // near their floor, so a linear scale would paint nearly all of them red).
    std::stable_sort(shown.begin(), shown.end(), [&](size_t a, size_t b) {
      return result.correspondences[a].weight < result.correspondences[b].weight;
    });
    const size_t n = shown.size();
    const size_t drawn = std::min(n, std::max<size_t>(max_lines, 1));
    visualization_msgs::Marker m;
    m.header.frame_id = frame_id;
    m.header.stamp = stamp;
    m.ns = inliers ? "inliers" : "outliers";
    m.id = 0;
    m.type = visualization_msgs::Marker::LINE_LIST;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.orientation.w = 1.0;
    // Inliers wide and coloured by weight (per vertex); outliers thin, grey and
    // faint, so that the matches the estimate rests on stand out.
    m.scale.x = inliers ? 0.006 : 0.003;
    m.color.r = m.color.g = m.color.b = 0.6f;
    m.color.a = inliers ? 1.0f : 0.35f;
    for (size_t j = 0; j < drawn; ++j) {
      // Evenly over the ranks, so that a thinned set keeps the whole range.
      const size_t rank = drawn > 1 ? j * (n - 1) / (drawn - 1) : n - 1;
      const auto& c = result.correspondences[shown[rank]];
      const Eigen::Vector3d s = (T_odom_source * c.source.cast<double>().homogeneous()).head<3>();
      const Eigen::Vector3d t = (T_odom_target * c.target.cast<double>().homogeneous()).head<3>() + target_offset;
      m.points.push_back(toPoint(s));
      m.points.push_back(toPoint(t));
      if (inliers) m.colors.insert(m.colors.end(), 2, weightColour(n > 1 ? float(rank) / float(n - 1) : 1.f));
    }
    // An empty LINE_LIST makes RViz complain; DELETE clears the old one instead.
    if (m.points.empty()) m.action = visualization_msgs::Marker::DELETE;
    markers.markers.push_back(m);
  }
  return markers;
}

sensor_msgs::PointCloud2 toCloudMsg(const cmhanet::PointCloud& cloud, const Eigen::Matrix4d& T,
                                    const std::string& frame_id, const ros::Time& stamp) {
  pcl::PointCloud<pcl::PointXYZRGB> out;
  out.resize(cloud.size());
  const cmhanet::Points moved = cmhanet::transformPoints(cloud.points, T);
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    auto& p = out[i];
    p.getVector3fMap() = moved.row(i).transpose();
    if (cloud.hasColors()) {
      p.r = static_cast<uint8_t>(std::clamp(cloud.colors(i, 0) * 255.f, 0.f, 255.f));
      p.g = static_cast<uint8_t>(std::clamp(cloud.colors(i, 1) * 255.f, 0.f, 255.f));
      p.b = static_cast<uint8_t>(std::clamp(cloud.colors(i, 2) * 255.f, 0.f, 255.f));
    } else {
      p.r = p.g = p.b = 200;
    }
  }
  sensor_msgs::PointCloud2 msg;
  pcl::toROSMsg(out, msg);
  msg.header.frame_id = frame_id;
  msg.header.stamp = stamp;
  return msg;
}

uint8_t toStatusState(cmhanet::odometry::TrackingState state) {
  using cmhanet::odometry::TrackingState;
  switch (state) {
    case TrackingState::Initializing:
      return RegistrationStatus::INITIALIZING;
    case TrackingState::Tracking:
      return RegistrationStatus::TRACKING;
    case TrackingState::Lost:
      return RegistrationStatus::LOST;
  }
  return RegistrationStatus::LOST;
}

}  // namespace cmhanet_ros
