#pragma once
// Frame-rate odometry: every frame is tracked against the current keyframe by the
// dense tracker (projective point-to-plane on the depth pyramid) from a
// constant-velocity prediction. It never runs the global front end itself: it
// asks for it (GlobalRequest) when it makes a keyframe, to check it, and when it
// is LOST, to relocalise; the answers come back through correctKeyframe() and
// relocalised() from another thread and are applied at the next frame.
// ROS-free: the nodelet feeds it frames and publishes what it returns.
#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cmhanet/geometry/rgbd_frame.hpp"
#include "cmhanet/odometry/keyframe_store.hpp"
#include "cmhanet/odometry/pose_uncertainty.hpp"
#include "cmhanet/tracking/dense_tracker.hpp"

namespace cmhanet::odometry {

enum class TrackingState { Initializing, Tracking, Lost };
std::string toString(TrackingState state);

using DepthPyramid = std::vector<cmhanet::DepthLevel>;

struct FrameOdometryOptions {
  cmhanet::DenseTrackerOptions dense;
  double keyframe_delta_trans = 0.10;      ///< metres from the keyframe before a new one is taken
  double keyframe_delta_angle_deg = 10.0;  ///< degrees from the keyframe before a new one is taken
  /// Fewer tracked pixels than this share also makes a new keyframe: the view is
  /// leaving the keyframe's (well above the tracker's own failure threshold).
  double keyframe_min_inlier_fraction = 0.6;
  /// A frame with valid depth at fewer than this share of its pixels (finest level)
  /// is not tracked: it cannot start the odometry (refused) and, while tracking,
  /// it is a loss (a covered lens) but not worth relocalising.
  double min_valid_fraction = 0.05;
  /// While lost with a relocalisation out, each frame is tried against the last
  /// keyframe (a brief glitch recovers at once) and tracked along the lost chain,
  /// for this long after the loss (s); after that along the chain only.
  double lost_retry_seconds = 0.5;
  /// While relocalising, a frame is taken (tried and tracked along the chain) only
  /// when this long (s) has passed since the chain's last one (constant velocity
  /// bridges the gap); the cores go to the relocalisation. 0: every frame.
  double lost_chain_interval = 0.1;
  /// Added to the tracker's covariance of every step before it is composed along
  /// the keyframe chain (pose) or differenced (twist).
  StepNoiseModel step_noise;
};

/// Work for the global front end, done in its own thread.
struct GlobalRequest {
  enum class Kind { CheckKeyframe, Relocalise };
  Kind kind = Kind::CheckKeyframe;
  uint64_t generation = 0;  ///< odometry generation (reset() starts a new one); stale answers are dropped
  int keyframe_id = -1;     ///< CheckKeyframe: the new keyframe's id
  int previous_id = -1;     ///< CheckKeyframe: the keyframe it was tracked from (-1 for the first)
  /// CheckKeyframe: tracked poses of the new and the previous keyframe. Relocalise:
  /// the last tracked pose (keyframes near it are tried first).
  Eigen::Matrix4d T_odom_frame = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d T_odom_previous = Eigen::Matrix4d::Identity();
  Covariance6 covariance = Covariance6::Zero();
  std::shared_ptr<const cmhanet::RgbdFrame> frame;
  std::shared_ptr<const DepthPyramid> pyramid;
  double stamp = 0.0;
  std::string frame_id;
};

struct OdometryUpdate {
  TrackingState state = TrackingState::Initializing;
  bool success = false;
  bool new_keyframe = false;
  bool origin = false;     ///< the first frame after a start or reset: the odometry origin
  bool recovered = false;  ///< tracked again after LOST (by the tracker or after a relocalisation)
  int keyframe_id = -1;    ///< the keyframe the frame was tracked against
  std::string message;     ///< why tracking failed, or what happened
  Eigen::Matrix4d T_odom_frame = Eigen::Matrix4d::Identity();  ///< valid when success
  Eigen::Matrix4d T_odom_keyframe = Eigen::Matrix4d::Identity();
  Covariance6 covariance = Covariance6::Zero();      ///< of T_odom_frame, in odom (grows along the keyframe chain)
  std::optional<Eigen::Matrix<double, 6, 1>> twist;  ///< child frame, from the previous tracked frame
  Covariance6 twist_covariance = Covariance6::Zero();
  cmhanet::DenseTrackResult dense;
  double pyramid_seconds = 0.0, track_seconds = 0.0;
  std::shared_ptr<const DepthPyramid> pyramid;  ///< of this frame
  std::optional<GlobalRequest> request;         ///< for the global thread, when one is due
};

class FrameOdometry {
 public:
  /// `store` only hands out keyframe ids (the global thread fills it).
  FrameOdometry(FrameOdometryOptions options, KeyframeStore& store);

  /// Tracks one frame. Throws cmhanet::InputError on a frame that cannot be used
  /// (bad intrinsics, wrong depth type, no depth to start from); the state is then unchanged.
  /// `motion_prior`: the camera's motion since the previous frame given here
  /// (previous <- this) by another odometry (guess_frame_id); while tracking it
  /// replaces the constant-velocity prediction.
  OdometryUpdate track(std::shared_ptr<const cmhanet::RgbdFrame> frame, double stamp, const std::string& frame_id,
                       const std::optional<Eigen::Matrix4d>& motion_prior = std::nullopt);

  /// Starts again: the next frame is the new origin. Answers to earlier requests are dropped.
  void reset();

  // From the global thread; applied at the start of the next track().
  /// Keyframe `id` was registered globally and its step from the previous
  /// keyframe is `T_previous_keyframe` instead of what was tracked: the keyframe and
  /// everything tracked from it move accordingly.
  void correctKeyframe(uint64_t generation, int id, const Eigen::Matrix4d& T_previous_keyframe_tracked,
                       const Eigen::Matrix4d& T_previous_keyframe);
  /// The answer to a Relocalise request: a keyframe to track from (nullopt: none found).
  struct Relocalisation {
    int keyframe_id = -1;
    Eigen::Matrix4d T_odom_keyframe = Eigen::Matrix4d::Identity();
    Covariance6 covariance = Covariance6::Zero();
    std::shared_ptr<const DepthPyramid> pyramid;
  };
  void relocalised(uint64_t generation, std::optional<Relocalisation> result);

  TrackingState state() const { return state_; }
  uint64_t generation() const;

 private:
  struct TrackedKeyframe {
    int id = -1;
    Eigen::Matrix4d T_odom = Eigen::Matrix4d::Identity();
    Covariance6 covariance = Covariance6::Zero();
    std::shared_ptr<const DepthPyramid> pyramid;
  };
  /// While a relocalisation is out the camera moves on (the global front end takes
  /// a second or two), so the frames that follow are tracked from the frame sent
  /// (the anchor) and then from one another: the answer, the anchor's pose, places
  /// the newest frame at once instead of leaving the tracker a gap it cannot bridge
  /// (which would ask again, round after round). Broken by a frame it cannot track.
  struct LostChain {
    /// A keyframe taken along the chain, as the tracker takes them: each is checked
    /// against the one before it once the chain is placed (neighbours overlap; the
    /// anchor and the chain's last keyframe, seconds apart, may not).
    struct Keyframe {
      std::shared_ptr<const cmhanet::RgbdFrame> frame;
      std::shared_ptr<const DepthPyramid> pyramid;
      double stamp = 0.0;
      std::string frame_id;
      Eigen::Matrix4d T_previous_keyframe = Eigen::Matrix4d::Identity();  ///< the one before (or the anchor) <- it
      Covariance6 covariance = Covariance6::Zero();                       ///< of that step, in the one before
    };
    std::shared_ptr<const DepthPyramid> anchor;                   ///< the frame sent to be relocalised
    double since = 0.0;                                           ///< the anchor's stamp
    double last_stamp = 0.0;                                      ///< of its last frame
    std::vector<Keyframe> keyframes;                              ///< taken after the anchor, in order
    Eigen::Matrix4d last_relative = Eigen::Matrix4d::Identity();  ///< its newest keyframe <- its last frame
    Eigen::Matrix4d velocity = Eigen::Matrix4d::Identity();       ///< its last frame <- the one before

    const std::shared_ptr<const DepthPyramid>& newest() const {
      return keyframes.empty() ? anchor : keyframes.back().pyramid;
    }
  };
  struct Inbox {
    std::vector<std::pair<int, Eigen::Matrix4d>> corrections;  ///< keyframe id, T_keyframe_old_new (right factor)
    std::optional<std::optional<Relocalisation>> relocalisation;
  };

  OdometryUpdate trackFrame(std::shared_ptr<const cmhanet::RgbdFrame> frame, double stamp, const std::string& frame_id,
                            const std::optional<Eigen::Matrix4d>& motion_prior);
  void applyInbox();
  /// Tracks a lost frame along lost_chain_ (or breaks it).
  void extendLostChain(const std::shared_ptr<const cmhanet::RgbdFrame>& frame,
                       const std::shared_ptr<const DepthPyramid>& pyramid, double stamp, const std::string& frame_id);
  /// The relocalisation's answer placed the chain's anchor: its newest frame follows.
  void resumeFromLostChain(const Relocalisation& found);
  /// Makes the frame the current keyframe at T_odom (a new id, after the current
  /// one) and returns the request to check it against the one before.
  GlobalRequest takeKeyframe(std::shared_ptr<const cmhanet::RgbdFrame> frame,
                             std::shared_ptr<const DepthPyramid> pyramid, double stamp, const std::string& frame_id,
                             const Eigen::Matrix4d& T_odom, const Covariance6& covariance);
  /// Makes `keyframe` current and remembers its pose for corrections (the last kRecentKeyframes).
  void setKeyframe(TrackedKeyframe keyframe);
  void startAt(const std::shared_ptr<const DepthPyramid>& pyramid, int valid_pixels, double stamp,
               OdometryUpdate& update);
  bool needsNewKeyframe(const Eigen::Matrix4d& T_keyframe_frame, double inlier_fraction) const;
  GlobalRequest makeRequest(GlobalRequest::Kind kind, std::shared_ptr<const cmhanet::RgbdFrame> frame,
                            std::shared_ptr<const DepthPyramid> pyramid, double stamp,
                            const std::string& frame_id) const;

  FrameOdometryOptions options_;
  KeyframeStore& store_;
  TrackingState state_ = TrackingState::Initializing;
  TrackedKeyframe keyframe_;
  std::map<int, Eigen::Matrix4d> recent_poses_;  ///< odometry poses of recent keyframes, for corrections
  Eigen::Matrix4d last_relative_ = Eigen::Matrix4d::Identity();     ///< keyframe <- last tracked frame
  Eigen::Matrix4d velocity_ = Eigen::Matrix4d::Identity();          ///< last tracked frame <- the one before
  std::optional<std::pair<double, Eigen::Matrix4d>> last_tracked_;  ///< stamp and odom pose
  bool relocalising_ = false;                                       ///< a Relocalise request is out
  std::optional<LostChain> lost_chain_;                             ///< while relocalising
  /// Checks of the keyframes taken along the lost chain, one sent with each next frame that sends nothing else.
  std::deque<GlobalRequest> deferred_checks_;

  mutable std::mutex inbox_mutex_;  // the global thread posts, the worker reads
  uint64_t generation_ = 0;         // guarded by inbox_mutex_
  Inbox inbox_;
};

}  // namespace cmhanet::odometry
