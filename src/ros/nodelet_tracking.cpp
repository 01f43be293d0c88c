#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>
#include <cmath>

#include "cmhanet/core/errors.hpp"
#include "cmhanet_ros/RegistrationStatus.h"
#include "cmhanet_ros/registration_nodelet.hpp"
#include "cmhanet_ros/ros_output.hpp"

// The worker: tracks each frame it reaches with the frame-rate odometry and
// publishes tf, odom, status and the aligned cloud.

namespace cmhanet_ros {

namespace {

// rtabmap's BAD_COVARIANCE: the variance of a quantity nothing is known of.
constexpr double kUnknownVariance = 9999.0;

}  // namespace

void RegistrationNodelet::workerLoop() {
  while (true) {
    Pending pending;
    {
      std::unique_lock<std::mutex> lock(pending_mutex_);
      pending_cv_.wait(lock, [this] { return stopping_ || pending_.has_value(); });
      if (stopping_) return;
      pending = std::move(*pending_);
      pending_.reset();
    }
    if (!paused_) process(pending);
  }
}

std::optional<Eigen::Matrix4d> RegistrationNodelet::lookup(const std::string& parent, const std::string& child,
                                                           const ros::Time& stamp, double wait,
                                                           std::string& why) const {
  try {
    return tf2::transformToEigen(tf_buffer_->lookupTransform(parent, child, stamp, ros::Duration(wait))).matrix();
  } catch (const tf2::TransformException& e) {
    why = e.what();
    return std::nullopt;
  }
}

std::optional<Eigen::Matrix4d> RegistrationNodelet::baseFromCamera(const Pending& pending) {
  if (pending.frame_id == pending.camera_frame) return Eigen::Matrix4d::Identity();
  std::string reason;
  const std::optional<Eigen::Matrix4d> T =
      lookup(pending.frame_id, pending.camera_frame, pending.stamp, options_.wait_for_transform_duration, reason);
  if (T) return T;
  const std::string why = "cannot place the camera '" + pending.camera_frame + "' on frame_id '" + pending.frame_id +
                          "' (" + reason +
                          "): publish that transform on tf (robot_state_publisher, static_transform_publisher) "
                          "or set frame_id to the camera's frame, or to \"\" for a bare camera";
  NODELET_WARN_THROTTLE(5.0, "%s", why.c_str());
  publishFailure(pending.stamp, why, false);
  return std::nullopt;
}

std::optional<Eigen::Matrix4d> RegistrationNodelet::guessedBase(const Pending& pending) {
  if (options_.guess_frame_id.empty()) return std::nullopt;
  std::string why;
  const std::optional<Eigen::Matrix4d> T =
      lookup(options_.guess_frame_id, pending.frame_id, pending.stamp, options_.wait_for_transform_duration, why);
  if (!T)
    NODELET_WARN_THROTTLE(5.0,
                          "no guess for this frame: %s; tracked from constant velocity, and no tf published "
                          "(odom -> %s needs the guess at the frame's stamp)",
                          why.c_str(), options_.guess_frame_id.c_str());
  return T;
}
std::string RegistrationNodelet::reparentingProblem(const std::string& child) {
  // Decided once per frame: after the node publishes odom -> child, tf shows odom
  // as its parent whatever the driver had published.
  const auto known = tf_children_.find(child);
  if (known != tf_children_.end()) return known->second;
  std::string parent, why;
  if (tf_buffer_->_getParent(child, ros::Time(0), parent) && !parent.empty() && parent != options_.odom_frame_id)
    why = "frame_id '" + child + "' already has the parent '" + parent + "' on tf; publishing " +
          options_.odom_frame_id + " -> " + child +
          " would take that frame over and break its tree: set frame_id to the root of the camera's tree (the "
          "driver's camera_link) or of the robot's (base_link), or publish_tf false";
  tf_children_[child] = why;
  if (!why.empty()) NODELET_ERROR("%s", why.c_str());
  return why;
}

void RegistrationNodelet::process(const Pending& pending) {
  try {
    if (options_.publish_tf) {
      const std::string why =
          reparentingProblem(options_.guess_frame_id.empty() ? pending.frame_id : options_.guess_frame_id);
      if (!why.empty()) {
        publishFailure(pending.stamp, why, false);
        return;
      }
    }
    const std::optional<Eigen::Matrix4d> T_base_camera = baseFromCamera(pending);
    if (!T_base_camera) return;
    const std::optional<Eigen::Matrix4d> T_guess_base = guessedBase(pending);
    OdometryUpdate update;
    BasePose base;
    {
      std::lock_guard<std::mutex> lock(tracker_mutex_);
      std::optional<Eigen::Matrix4d> motion_prior;
      if (T_guess_base)
        motion_prior = motion_guess_.cameraMotion(*T_guess_base, *T_base_camera);
      else
        motion_guess_.forget();
      update = odometry_->track(pending.frame, pending.stamp.toSec(), pending.frame_id, motion_prior);
      base = base_odometry_.toBase(update, *T_base_camera);
    }
    if (update.request) {
      size_t skipped = 0;
      {
        std::lock_guard<std::mutex> lock(global_mutex_);
        // A relocalisation goes first: no pose is published until it is answered,
        // while a keyframe check only confirms poses already out.
        if (update.request->kind == GlobalRequest::Kind::Relocalise) {
          global_queue_.push_front(std::move(*update.request));
        } else {
          global_queue_.push_back(std::move(*update.request));
          skipped = dropChecksBehind();
        }
      }
      if (skipped > 0) {
        NODELET_WARN_THROTTLE(10.0,
                              "the global front end is behind the keyframes: %zu keyframe checks skipped (the "
                              "oldest waiting ones; their keyframes are not stored)",
                              skipped);
        std::lock_guard<std::mutex> lock(stats_mutex_);
        checks_skipped_ += static_cast<uint32_t>(skipped);
      }
      global_cv_.notify_all();  // two threads wait, each for its own kind
    }
    publishUpdate(pending, update, base, T_guess_base);
  } catch (const cmhanet::InputError& e) {
    NODELET_WARN_THROTTLE(5.0, "rejected frame: %s", e.what());
    publishFailure(pending.stamp, e.what(), true);
  } catch (const std::exception& e) {
    NODELET_ERROR_THROTTLE(5.0, "tracking failed: %s", e.what());
    publishFailure(pending.stamp, std::string("internal error: ") + e.what(), false);
  }
}

void RegistrationNodelet::publishUpdate(const Pending& pending, const OdometryUpdate& update, const BasePose& base,
                                        const std::optional<Eigen::Matrix4d>& T_guess_base) {
  const cmhanet::DenseTrackResult& r = update.dense;
  if (!update.success && options_.publish_null_when_lost) {
    // rtabmap's "no pose": a zero pose with a valid quaternion and BAD_COVARIANCE
    // (9999) on every diagonal, so that a filter gives it no weight.
    nav_msgs::Odometry null;
    null.header.stamp = pending.stamp;
    null.header.frame_id = options_.odom_frame_id;
    null.child_frame_id = pending.frame_id;
    null.pose.pose.orientation.w = 1.0;
    for (int k = 0; k < 6; ++k) null.pose.covariance[k * 7] = null.twist.covariance[k * 7] = kUnknownVariance;
    odom_pub_.publish(null);
  }
  if (update.success) {
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = pending.stamp;
    tf.header.frame_id = options_.odom_frame_id;
    tf.child_frame_id = pending.frame_id;
    tf.transform = toTransformMsg(base.T_odom_base);
    nav_msgs::Odometry odom;
    odom.header = tf.header;
    odom.child_frame_id = pending.frame_id;
    odom.pose.pose.position.x = tf.transform.translation.x;
    odom.pose.pose.position.y = tf.transform.translation.y;
    odom.pose.pose.position.z = tf.transform.translation.z;
    odom.pose.pose.orientation = tf.transform.rotation;
    // With a guess frame the base already has a parent (the guess): tf gets the
    // correction odom -> guess, and nothing when this frame's guess is missing.
    if (!options_.guess_frame_id.empty() && T_guess_base) {
      tf.child_frame_id = options_.guess_frame_id;
      tf.transform = toTransformMsg(MotionGuess::correction(base.T_odom_base, *T_guess_base));
    }
    if (options_.publish_tf && (options_.guess_frame_id.empty() || T_guess_base)) tf_broadcaster_->sendTransform(tf);
    if (loops_ && options_.publish_tf && loops_->localised()) publishMapToOdom(pending.stamp);

    for (int k = 0; k < 36; ++k) odom.pose.covariance[k] = base.covariance(k / 6, k % 6);
    if (base.twist) {
      const auto& v = *base.twist;
      odom.twist.twist.linear.x = v(0), odom.twist.twist.linear.y = v(1), odom.twist.twist.linear.z = v(2);
      odom.twist.twist.angular.x = v(3), odom.twist.twist.angular.y = v(4), odom.twist.twist.angular.z = v(5);
      for (int k = 0; k < 36; ++k) odom.twist.covariance[k] = base.twist_covariance(k / 6, k % 6);
    } else {
      // First frame after a start or a loss: no motion known yet (rtabmap's BAD_COVARIANCE).
      for (int k = 0; k < 6; ++k) odom.twist.covariance[k * 7] = kUnknownVariance;
    }
    odom_pub_.publish(odom);
    if (update.origin) display_->reset();  // a start, ~reset or a restarted clock: a new trajectory
    display_->addPose(pending.stamp, base.T_odom_base);
  }
  TrackingState previous;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);  // ~reset writes it from the service thread
    previous = last_state_;
  }
  if (!update.success && previous != TrackingState::Lost) NODELET_WARN("tracking LOST: %s", update.message.c_str());
  if (update.recovered) NODELET_INFO("tracking recovered against keyframe %d", update.keyframe_id);

  RegistrationStatus status;
  status.header.stamp = pending.stamp;
  status.header.frame_id = pending.frame_id;
  status.success = update.success;
  status.state = toStatusState(update.state);
  status.message = update.message;
  status.front_end = "dense_tracker";
  status.inliers = r.inliers;
  status.inlier_ratio = static_cast<float>(r.inlier_fraction);
  status.overlap = static_cast<float>(r.inlier_fraction);
  status.stage_names = {"pyramid", "dense_track"};
  status.stage_seconds = {static_cast<float>(update.pyramid_seconds), static_cast<float>(update.track_seconds)};
  status.keyframe_id = static_cast<uint32_t>(std::max(update.keyframe_id, 0));
  status.latency_seconds = static_cast<float>((ros::Time::now() - pending.stamp).toSec());
  const double wall_latency = (ros::WallTime::now() - pending.arrival).toSec();
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++processed_;
    if (!update.success) ++lost_;
    last_keyframe_id_ = std::max(update.keyframe_id, 0);
    last_state_ = update.state;
    last_latency_ = status.latency_seconds;
    last_wall_latency_ = wall_latency;
    last_tracker_seconds_ = update.pyramid_seconds + update.track_seconds;
    last_problem_ = update.success ? "" : update.message;
    fillCounters(status);
  }
  status_pub_.publish(status);
  if (update.success && cloud_pub_.getNumSubscribers() > 0 && update.pyramid && update.pyramid->size() > 1)
    cloud_pub_.publish(toCloudMsg(cmhanet::vertexCloud((*update.pyramid)[1]), base.T_odom_camera,
                                  options_.odom_frame_id, pending.stamp));
}
}  // namespace cmhanet_ros
