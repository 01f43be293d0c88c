#include <malloc.h>

#include <algorithm>

#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet_ros/RegistrationStatus.h"
#include "cmhanet_ros/registration_nodelet.hpp"
#include "cmhanet_ros/ros_output.hpp"

// What the node says about itself: the status of a failed frame, the watchdog's
// explanations and the diagnostics.

namespace cmhanet_ros {

namespace {

void returnFreedMemory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

}  // namespace

void RegistrationNodelet::fillCounters(RegistrationStatus& status) const {
  status.frames_received = received_;
  status.frames_processed = processed_;
  status.frames_dropped = dropped_;
  status.frames_rejected = rejected_;
  status.frames_lost = lost_;
  status.keyframe_checks = checks_;
  status.keyframe_disagreements = disagreements_;
  status.keyframe_disagreements_kept = disagreements_kept_;
  status.relocalisations = relocalisations_;
  status.loop_candidates = static_cast<uint32_t>(loop_stats_.candidates);
  status.loop_closures_verified = static_cast<uint32_t>(loop_stats_.verified);
  status.loop_closures_accepted = static_cast<uint32_t>(loop_stats_.accepted);
  status.loop_closures_rejected = static_cast<uint32_t>(loop_stats_.rejected);
  status.global_confidence = static_cast<float>(last_global_confidence_);
  status.map_keyframes = static_cast<uint32_t>(loop_stats_.map_keyframes);
  status.map_localised = loop_stats_.map_keyframes > 0 && loop_stats_.localised;
}

void RegistrationNodelet::publishFailure(const ros::Time& stamp, const std::string& message, bool rejected) {
  RegistrationStatus status;
  status.header.stamp = stamp;
  status.success = false;
  status.front_end = options_.registration.method;
  status.message = message;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (rejected) ++rejected_;
    last_problem_ = message;
    status.state = toStatusState(last_state_);
    fillCounters(status);
    // Not tracker_->currentKeyframeId(): the worker writes it while this runs on
    // the manager's and the watchdog's threads.
    status.keyframe_id = static_cast<uint32_t>(last_keyframe_id_);
  }
  status_pub_.publish(status);
}
void RegistrationNodelet::onWatchdog(const ros::WallTimerEvent& event) {
  const double dt = event.last_real.isZero() ? 1.0 : std::max(1e-3, (event.current_real - event.last_real).toSec());
  const InputMonitor::Window window = monitor_.takeWindow();
  std::string explanation;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    input_rates_.clear();
    for (const auto& topic : input_topics_)
      input_rates_[topic] = window.counts.count(topic) ? window.counts.at(topic) / dt : 0.0;
    silent_seconds_ = window.synchronised > 0 ? 0.0 : silent_seconds_ + dt;
    if (silent_seconds_ >= options_.warn_period) {
      explanation =
          InputMonitor::explainNoSync(window, input_topics_, options_.approx_sync, options_.approx_sync_max_interval);
      last_problem_ = explanation;
      silent_seconds_ = 0.0;
    }
  }
  if (!explanation.empty()) {
    NODELET_WARN("%s", explanation.c_str());
    publishFailure(ros::Time::now(), explanation, false);
  }
  // The model keeps freed memory in the heap for the encoder's speed; what the
  // last seconds freed (evicted keyframes, a relocalisation's working set) goes
  // back to the system every five seconds, so that the heap holds one encode's
  // working set, not the largest of every arena since the start.
  if (registrar_->network() && ++trim_countdown_ % 5 == 0) returnFreedMemory();
  // force_update: update() paces itself by ros::Time, which stands still on sim
  // time when a replay's /clock stops or never starts, exactly when the node has
  // something to say. The watchdog's wall-clock second paces it instead.
  updater_->force_update();
}

void RegistrationNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  size_t checks_waiting = 0, relocalisations_waiting = 0;
  {
    std::lock_guard<std::mutex> lock(global_mutex_);
    for (const GlobalRequest& r : global_queue_)
      ++(r.kind == GlobalRequest::Kind::CheckKeyframe ? checks_waiting : relocalisations_waiting);
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  status.add("keyframe checks waiting", checks_waiting);
  status.add("keyframe checks skipped (the global front end was behind)", checks_skipped_);
  status.add("relocalisations waiting", relocalisations_waiting);
  if (!last_problem_.empty())
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, last_problem_);
  else if (!map_problem_.empty())
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, map_problem_);
  else
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, toString(last_state_));
  for (const auto& [topic, rate] : input_rates_) status.add(topic + " rate (Hz)", rate);
  status.add("rgb - depth stamp offset (s)", last_stamp_offset_);
  status.add("latency, stamp to tf (s)", last_latency_);
  status.add("latency, arrival to tf, wall clock (s)", last_wall_latency_);
  status.add("odom frame", options_.odom_frame_id);
  status.add("moving frame", options_.frame_id.empty() ? std::string("the colour image's") : options_.frame_id);
  status.add("rgb transport", options_.rgb_transport);
  status.add("depth transport", options_.subscribe_cloud ? std::string("cloud") : options_.depth_transport);
  status.add("depth path", !depth_registered_   ? std::string("none yet")
                           : *depth_registered_ ? std::string("registered to colour")
                                                : std::string("unregistered: depth/camera_info and the depth -> "
                                                              "colour extrinsic from tf"));
  status.add("parameters refused", parameter_problems_.size());
  for (size_t k = 0; k < parameter_problems_.size(); ++k)
    status.add("parameter problem " + std::to_string(k + 1), parameter_problems_[k]);
  std::string unknown;
  for (const auto& name : unknown_parameters_) unknown += (unknown.empty() ? "" : ", ") + name;
  status.add("parameters not this node's (ignored)", unknown.empty() ? std::string("none") : unknown);
  status.add("frames received", received_);
  status.add("frames processed", processed_);
  status.add("frames dropped (newest-frame policy)", dropped_);
  status.add("frames lost (tracker failed)", lost_);
  status.add("tracker time, last frame (s)", last_tracker_seconds_);
  status.add("keyframe checks by the global front end", checks_);
  status.add("of them disagreeing with the tracker", disagreements_);
  status.add("of those kept: the frames support the tracked step too", disagreements_kept_);
  status.add("of them not verified (global registration failed)", unverified_);
  status.add("confidence of the last global registration (p right)", last_global_confidence_);
  status.add("relocalisations (succeeded / tried)",
             std::to_string(relocalisations_) + " / " + std::to_string(relocalisation_attempts_));
  if (loops_) {
    status.add("loop closures (candidates / verified / accepted / rejected by the graph)",
               std::to_string(loop_stats_.candidates) + " / " + std::to_string(loop_stats_.verified) + " / " +
                   std::to_string(loop_stats_.accepted) + " / " + std::to_string(loop_stats_.rejected));
    status.add("keyframes in the pose graph", loop_stats_.keyframes);
    if (loop_stats_.map_keyframes > 0)
      status.add("loaded map (keyframes / localised in it / registrations to localise)",
                 std::to_string(loop_stats_.map_keyframes) + " / " + (loop_stats_.localised ? "yes" : "not yet") +
                     " / " + std::to_string(loop_stats_.localisation_attempts));
    status.add("pose graph solve (ms, last / longest)", std::to_string(1000.0 * loop_stats_.last_solve_seconds) +
                                                            " / " +
                                                            std::to_string(1000.0 * loop_stats_.max_solve_seconds));
  }
  status.add("frames rejected (bad input)", rejected_);
  status.add("of them for their stamp (0, repeated or older)", refused_stamps_);
  status.add("restarts (clock jumped back)", restarts_);
  status.add("front end", options_.registration.method);
  status.add("model file", options_.model.empty() ? std::string("none") : options_.model);
  if (const auto* network = registrar_->network()) {
    status.add("model hash (FNV-1a 64)", network->hash());
    status.add("model training step", network->config().training_step);
  }
  if (!model_problem_.empty()) status.add("model problem", model_problem_);
  if (!map_problem_.empty()) status.add("map problem", map_problem_);
  status.add("keyframes", store_->size());
}
}  // namespace cmhanet_ros
