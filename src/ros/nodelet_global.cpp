#include <sys/resource.h>
#include <unistd.h>
#include <visualization_msgs/MarkerArray.h>

#include <cerrno>
#include <cstring>

#include "cmhanet/core/errors.hpp"
#include "cmhanet_ros/registration_nodelet.hpp"
#include "cmhanet_ros/ros_output.hpp"

// The global threads: keyframe checks (niced, in order) and relocalisations,
// each served by the global front end without holding up the worker.

namespace cmhanet_ros {

namespace {

// Keyframe checks that may wait for the global front end (doc/decisions/node-memory.md).
constexpr size_t kMaxWaitingChecks = 8;

}  // namespace

size_t RegistrationNodelet::dropChecksBehind() {
  // Each waiting check holds its frame and depth pyramid (a few MB): when the
  // global front end cannot keep up (a loaded computer, a bag played fast), the
  // oldest checks give way, as the newest frame does for the tracker. Requests of
  // an earlier odometry generation would be skipped when served; they go now.
  const uint64_t generation = odometry_->generation();
  for (auto it = global_queue_.begin(); it != global_queue_.end();)
    it = it->generation != generation ? global_queue_.erase(it) : std::next(it);
  size_t dropped = 0;
  size_t waiting = std::count_if(global_queue_.begin(), global_queue_.end(),
                                 [](const GlobalRequest& r) { return r.kind == GlobalRequest::Kind::CheckKeyframe; });
  for (auto it = global_queue_.begin(); waiting > kMaxWaitingChecks && it != global_queue_.end();)
    if (it->kind == GlobalRequest::Kind::CheckKeyframe) {
      it = global_queue_.erase(it);
      --waiting;
      ++dropped;
    } else {
      ++it;
    }
  return dropped;
}
void RegistrationNodelet::globalLoop(GlobalRequest::Kind kind) {
  // Raising one's own nice value needs no privilege; per thread on Linux.
  if (kind == GlobalRequest::Kind::CheckKeyframe && options_.keyframe_check_nice != 0 &&
      setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), options_.keyframe_check_nice) != 0)
    NODELET_WARN("keyframe_check_nice %d not applied: %s", options_.keyframe_check_nice, std::strerror(errno));
  const auto first_of_kind = [this, kind] {
    return std::find_if(global_queue_.begin(), global_queue_.end(),
                        [kind](const GlobalRequest& r) { return r.kind == kind; });
  };
  // The newest keyframe prepared ahead of its check (generation, id): once each.
  std::pair<uint64_t, int> prepared_ahead{0, -1};
  while (true) {
    GlobalRequest request;
    std::optional<GlobalRequest> ahead;
    {
      std::unique_lock<std::mutex> lock(global_mutex_);
      // Checks also wait while a relocalisation is out: it has the cores to itself
      // (with a check in progress finishing at its lower priority).
      global_cv_.wait(lock, [&] {
        return global_stopping_ || (first_of_kind() != global_queue_.end() &&
                                    (kind == GlobalRequest::Kind::Relocalise || !relocalisation_running_));
      });
      if (global_stopping_) return;
      const auto next = first_of_kind();
      // Checks behind: the newest keyframe is prepared first (its check keeps the
      // preparation), so that a loss now is relocalised against it without
      // encoding it then. The checks themselves stay in order.
      const auto newest = std::find_if(global_queue_.rbegin(), global_queue_.rend(), [](const GlobalRequest& r) {
        return r.kind == GlobalRequest::Kind::CheckKeyframe;
      });
      if (kind == GlobalRequest::Kind::CheckKeyframe && newest != global_queue_.rend() && &*newest != &*next &&
          std::make_pair(newest->generation, newest->keyframe_id) != prepared_ahead) {
        ahead = *newest;
        prepared_ahead = {newest->generation, newest->keyframe_id};
      } else {
        request = std::move(*next);
        global_queue_.erase(next);
        if (kind == GlobalRequest::Kind::Relocalise)
          relocalisation_running_ = true;
        else
          checking_ = request;
      }
    }
    if (ahead) {
      try {
        if (ahead->generation == odometry_->generation()) keyframe_registration_->prepareAhead(*ahead);
      } catch (const std::exception& e) {  // its check meets it again and reports it
        NODELET_ERROR_THROTTLE(5.0, "keyframe %d could not be prepared ahead of its check: %s", ahead->keyframe_id,
                               e.what());
      }
      continue;
    }
    if (request.generation == odometry_->generation()) serve(request);  // else asked before a reset
    {
      std::lock_guard<std::mutex> lock(global_mutex_);
      if (kind == GlobalRequest::Kind::Relocalise)
        relocalisation_running_ = false;
      else
        checking_.reset();
    }
    if (kind == GlobalRequest::Kind::Relocalise) global_cv_.notify_all();
  }
}

void RegistrationNodelet::serve(const GlobalRequest& request) {
  try {
    if (request.kind == GlobalRequest::Kind::CheckKeyframe) {
      const KeyframeCheck check = keyframe_registration_->check(request);
      if (check.disagrees && options_.keyframes.correct)
        odometry_->correctKeyframe(request.generation, check.keyframe_id, check.T_previous_tracked,
                                   check.T_previous_keyframe);
      publishCheck(request, check);
      if (loops_) closeLoops(request, check);
    } else {
      // The tracker's newest keyframe may not be stored yet, its check in progress
      // or waiting (behind on a loaded machine): the relocalisation tries it first.
      std::optional<GlobalRequest> unchecked;
      {
        std::lock_guard<std::mutex> lock(global_mutex_);
        const auto consider = [&](const GlobalRequest& check) {
          if (check.kind == GlobalRequest::Kind::CheckKeyframe && check.generation == request.generation &&
              (!unchecked || check.keyframe_id > unchecked->keyframe_id))
            unchecked = check;
        };
        if (checking_) consider(*checking_);
        for (const GlobalRequest& waiting : global_queue_) consider(waiting);
      }
      const RelocalisationAttempt attempt =
          keyframe_registration_->relocalise(request, unchecked ? &*unchecked : nullptr);
      std::optional<FrameOdometry::Relocalisation> found;
      if (attempt.success)
        found = FrameOdometry::Relocalisation{attempt.keyframe_id, attempt.T_odom_frame, attempt.result.covariance,
                                              request.pyramid};
      odometry_->relocalised(request.generation, found);
      if (loops_ && request.generation == odometry_->generation()) loops_->addRelocalisation(attempt, request.stamp);
      publishRelocalisation(request, attempt);
    }
  } catch (const std::exception& e) {
    NODELET_ERROR_THROTTLE(5.0, "global registration failed: %s", e.what());
    if (request.kind == GlobalRequest::Kind::Relocalise) odometry_->relocalised(request.generation, std::nullopt);
  }
}

void RegistrationNodelet::publishCheck(const GlobalRequest& request, const KeyframeCheck& check) {
  const ros::Time stamp(request.stamp);
  const Eigen::Matrix4d T_odom_first_camera = odomFromFirstCamera();
  if (request.frame) display_->publishKeyframe(*request.frame, T_odom_first_camera * check.T_odom_keyframe, stamp);
  if (check.previous_id < 0) return;  // the first keyframe: nothing to check against
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++checks_;
    last_global_confidence_ = check.result.confidence;
    if (!check.registered) ++unverified_;
    if (check.disagrees) ++disagreements_;
    if (check.tracked_supported) ++disagreements_kept_;
  }
  if (check.disagrees)
    NODELET_WARN(
        "keyframe %d: the global front end (%s) disagrees with the tracked step from keyframe %d by "
        "%.3f m / %.1f deg; %s",
        check.keyframe_id, toString(check.result.front_end).c_str(), check.previous_id, check.disagreement_m,
        check.disagreement_deg,
        check.tracked_supported      ? "kept the tracked step: the frames support it as well"
        : options_.keyframes.correct ? "corrected"
                                     : "kept the tracked step (keyframe_check_correct: false)");
  else
    NODELET_DEBUG("keyframe %d: %s", check.keyframe_id, check.message.c_str());
  const cmhanet::RegistrationResult& r = check.result;
  if (r.correspondences.empty()) return;
  std_msgs::Header header;
  header.stamp = stamp;
  header.frame_id = "keyframe_" + std::to_string(check.previous_id);
  if (correspondences_pub_.getNumSubscribers() > 0)
    correspondences_pub_.publish(toCorrespondenceArray(r, header, "keyframe_" + std::to_string(check.keyframe_id)));
  if (check.registered) {  // latched, built whether or not RViz listens yet
    const Eigen::Vector3d offset(options_.marker_target_offset[0], options_.marker_target_offset[1],
                                 options_.marker_target_offset[2]);
    markers_pub_.publish(toCorrespondenceMarkers(r, T_odom_first_camera * check.T_odom_keyframe,
                                                 T_odom_first_camera * check.T_odom_previous, options_.odom_frame_id,
                                                 stamp, offset));
  }
}

void RegistrationNodelet::publishRelocalisation(const GlobalRequest& request, const RelocalisationAttempt& attempt) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++relocalisation_attempts_;
    last_global_confidence_ = attempt.result.confidence;
    if (attempt.success) ++relocalisations_;
  }
  std::string stages;
  for (const auto& t : attempt.timings)
    if (t.seconds >= 0.01) stages += " " + t.stage + " " + std::to_string(static_cast<int>(1000 * t.seconds));
  if (attempt.success)
    NODELET_INFO(
        "relocalised the frame at %.3f against keyframe %d (at %.3f; %s, %d tried, %d frames prepared) in %.2f s "
        "(ms:%s)",
        request.stamp, attempt.matched_id, attempt.matched_stamp, toString(attempt.result.front_end).c_str(),
        attempt.tried, attempt.prepared_now, attempt.seconds(), stages.c_str());
  else
    NODELET_WARN_THROTTLE(2.0, "relocalisation failed in %.2f s (ms:%s): %s", attempt.seconds(), stages.c_str(),
                          attempt.message.c_str());
}
}  // namespace cmhanet_ros
