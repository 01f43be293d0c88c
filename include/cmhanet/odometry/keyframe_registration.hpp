#pragma once
// The global front end's work for the odometry, run in its own thread by the
// nodelet: (a) prepare a new keyframe (network encoding or FPFH), store it, and
// register it globally against the keyframe it was tracked from, checking the
// tracked step; (b) relocalise a frame the tracker lost against the keyframe
// store, nearest keyframes first. ROS-free.
#include <Eigen/Core>
#include <map>
#include <mutex>
#include <string>

#include "cmhanet/odometry/frame_odometry.hpp"
#include "cmhanet/odometry/keyframe_store.hpp"
#include "cmhanet/registration/registration.hpp"

namespace cmhanet::odometry {

struct KeyframeRegistrationOptions {
  /// A global registration farther than this from the tracked step disagrees with it.
  double max_disagreement_m = 0.05;
  double max_disagreement_deg = 5.0;
  /// On disagreement, trust the global registration (its success test passed) over the tracked step.
  bool correct = true;
  /// Keyframes tried per relocalisation, nearest to the last tracked pose first; 0 = all.
  size_t relocalise_candidates = 10;
  /// Stored keyframes keep their frames compressed (Keyframe::keepSource), so that
  /// the map they make can be saved: on with loop closing.
  bool keep_sources = false;
};

struct KeyframeCheck {
  int keyframe_id = -1, previous_id = -1;
  bool stored = false;      ///< prepared and in the store (false: the frame could not be prepared)
  bool registered = false;  ///< global registration passed its success test
  bool disagrees = false;   ///< registered, and farther from the tracked step than the limits
  /// disagrees, and the tracked step (refined) passes the success test too, far
  /// from the global answer: the tracked step is kept, not corrected.
  bool tracked_supported = false;
  double disagreement_m = 0.0, disagreement_deg = 0.0;
  Eigen::Matrix4d T_previous_tracked = Eigen::Matrix4d::Identity();   ///< previous keyframe <- keyframe, tracked
  Eigen::Matrix4d T_previous_keyframe = Eigen::Matrix4d::Identity();  ///< the step kept in the store
  Eigen::Matrix4d T_odom_previous = Eigen::Matrix4d::Identity(), T_odom_keyframe = Eigen::Matrix4d::Identity();
  cmhanet::RegistrationResult result;  ///< T_target_source = previous keyframe <- keyframe
  std::string message;
};

struct RelocalisationAttempt {
  bool success = false;
  int keyframe_id = -1;        ///< the relocalised frame, stored as a keyframe
  int matched_id = -1;         ///< the keyframe it was registered to
  double matched_stamp = 0.0;  ///< that keyframe's stamp (which frame it was, in the log)
  int tried = 0;               ///< keyframes tried
  int prepared_now =
      0;  ///< frames prepared by this attempt: the lost one, and the unchecked keyframe unless it was ready
  Eigen::Matrix4d T_odom_frame = Eigen::Matrix4d::Identity(), T_odom_matched = Eigen::Matrix4d::Identity();
  cmhanet::RegistrationResult result;  ///< the successful one, or the last tried
  std::string message;
  /// Wall time per stage: the frame's preparation, then every candidate's
  /// registration summed by stage (what a slow relocalisation spent its time on).
  std::vector<cmhanet::StageTiming> timings;
  double seconds() const;
};

class KeyframeRegistration {
 public:
  KeyframeRegistration(const cmhanet::Registrar& registrar, KeyframeStore& store,
                       KeyframeRegistrationOptions options = {});

  KeyframeCheck check(const GlobalRequest& request);
  /// Tries `unchecked` first when given: the tracker's newest keyframe, whose check
  /// still waits in the queue (on a loaded machine checks fall seconds behind, and
  /// the stored keyframes end where the camera was well before the loss). It is
  /// tried at its tracked pose, and its preparation is kept for its check.
  RelocalisationAttempt relocalise(const GlobalRequest& request, const GlobalRequest* unchecked = nullptr);
  /// Prepares a keyframe whose check still waits and keeps the preparation for its
  /// check (and for a relocalisation meanwhile): the check thread does this for the
  /// newest keyframe when checks fall behind, so that a relocalisation finds it
  /// ready instead of encoding it while the camera waits. False when there was
  /// nothing to do (already prepared or stored) or the frame cannot be prepared.
  bool prepareAhead(const GlobalRequest& keyframe);

 private:
  using EarlyKey = std::pair<uint64_t, int>;  ///< generation, keyframe id (ids restart after a reset)
  /// What prepared_early_ does with a keyframe's preparation once it is handed out.
  enum class Early { Take, Keep };
  /// A keyframe's preparation, made early (prepareAhead, relocalise) or now (`now`
  /// says which). Keep: it stays, or goes, in prepared_early_ for the keyframe's
  /// own check (relocalisation uses a keyframe before its check); Take: it leaves.
  std::shared_ptr<const cmhanet::PreparedFrame> prepared(const GlobalRequest& keyframe, Early early,
                                                         bool* now = nullptr);
  /// Two steps farther apart than the disagreement limits.
  bool farApart(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) const;
  const cmhanet::Registrar& registrar_;
  KeyframeStore& store_;
  KeyframeRegistrationOptions options_;
  /// Unchecked keyframes prepared early, until their check (checks run in order:
  /// one drops those before it, e.g. of an odometry reset since). Check and
  /// relocalisation run in their own threads.
  std::mutex prepared_early_mutex_;
  std::map<EarlyKey, std::shared_ptr<const cmhanet::PreparedFrame>> prepared_early_;
};

}  // namespace cmhanet::odometry
