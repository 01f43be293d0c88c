#include "cmhanet/odometry/frame_odometry.hpp"

#include <opencv2/core.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/core/stopwatch.hpp"
#include "cmhanet/registration/metrics.hpp"

namespace cmhanet::odometry {

namespace {

constexpr size_t kRecentKeyframes = 64;  // corrections further back than this are not applied
// A lost chain longer than this (a relocalisation that takes very long) is given
// up: each of its keyframes holds a frame and a pyramid until the answer comes.
constexpr size_t kMaxLostChainKeyframes = 32;

}  // namespace

std::string toString(TrackingState state) {
  switch (state) {
    case TrackingState::Initializing:
      return "INITIALIZING";
    case TrackingState::Tracking:
      return "TRACKING";
    case TrackingState::Lost:
      return "LOST";
  }
  return "UNKNOWN";
}

FrameOdometry::FrameOdometry(FrameOdometryOptions options, KeyframeStore& store)
    : options_(std::move(options)), store_(store) {}

uint64_t FrameOdometry::generation() const {
  std::lock_guard<std::mutex> lock(inbox_mutex_);
  return generation_;
}

void FrameOdometry::reset() {
  {
    std::lock_guard<std::mutex> lock(inbox_mutex_);
    ++generation_;
    inbox_ = Inbox{};
  }
  state_ = TrackingState::Initializing;
  keyframe_ = TrackedKeyframe{};
  recent_poses_.clear();
  last_relative_.setIdentity();
  velocity_.setIdentity();
  last_tracked_.reset();
  relocalising_ = false;
  lost_chain_.reset();
  deferred_checks_.clear();
}

void FrameOdometry::correctKeyframe(uint64_t generation, int id, const Eigen::Matrix4d& T_previous_keyframe_tracked,
                                    const Eigen::Matrix4d& T_previous_keyframe) {
  std::lock_guard<std::mutex> lock(inbox_mutex_);
  if (generation != generation_) return;
  inbox_.corrections.emplace_back(id, T_previous_keyframe_tracked.inverse() * T_previous_keyframe);
}

void FrameOdometry::relocalised(uint64_t generation, std::optional<Relocalisation> result) {
  std::lock_guard<std::mutex> lock(inbox_mutex_);
  if (generation != generation_) return;
  inbox_.relocalisation = std::move(result);
}

void FrameOdometry::applyInbox() {
  Inbox inbox;
  {
    std::lock_guard<std::mutex> lock(inbox_mutex_);
    std::swap(inbox, inbox_);
  }
  for (const auto& [id, E] : inbox.corrections) {
    const auto it = recent_poses_.find(id);
    if (it == recent_poses_.end()) continue;
    // The keyframe moves by a right factor E; what was tracked from it (later
    // keyframes, the current pose) keeps its place relative to it, which is the
    // left factor D = T E T^-1 in odom.
    const Eigen::Matrix4d D = it->second * E * it->second.inverse();
    for (auto later = it; later != recent_poses_.end(); ++later) later->second = D * later->second;
    if (keyframe_.id >= id) keyframe_.T_odom = D * keyframe_.T_odom;
    if (last_tracked_) last_tracked_->second = D * last_tracked_->second;
  }
  if (inbox.relocalisation) {
    relocalising_ = false;
    const auto& found = *inbox.relocalisation;
    if (found && state_ == TrackingState::Lost) {
      setKeyframe(TrackedKeyframe{found->keyframe_id, found->T_odom_keyframe, found->covariance, found->pyramid});
      last_relative_.setIdentity();  // the next frame is tracked from where that frame was
      velocity_.setIdentity();
      if (lost_chain_) resumeFromLostChain(*found);
    }
    lost_chain_.reset();
  }
}

void FrameOdometry::resumeFromLostChain(const Relocalisation& found) {
  const LostChain& chain = *lost_chain_;
  if (chain.anchor != found.pyramid) return;  // an answer for another frame: from there
  last_relative_ = chain.last_relative;
  // Each keyframe the chain took becomes a keyframe in turn, placed from the
  // anchor's answer, and goes to the global thread to be checked against the one
  // before it and stored like any other.
  for (const LostChain::Keyframe& taken : chain.keyframes)
    deferred_checks_.push_back(takeKeyframe(
        taken.frame, taken.pyramid, taken.stamp, taken.frame_id, keyframe_.T_odom * taken.T_previous_keyframe,
        composeCovariance(keyframe_.T_odom, keyframe_.covariance, taken.covariance)));
}

GlobalRequest FrameOdometry::takeKeyframe(std::shared_ptr<const cmhanet::RgbdFrame> frame,
                                          std::shared_ptr<const DepthPyramid> pyramid, double stamp,
                                          const std::string& frame_id, const Eigen::Matrix4d& T_odom,
                                          const Covariance6& covariance) {
  GlobalRequest check = makeRequest(GlobalRequest::Kind::CheckKeyframe, std::move(frame), pyramid, stamp, frame_id);
  check.previous_id = keyframe_.id;
  check.T_odom_previous = keyframe_.T_odom;
  setKeyframe(TrackedKeyframe{store_.reserveId(), T_odom, covariance, std::move(pyramid)});
  check.keyframe_id = keyframe_.id;
  check.T_odom_frame = keyframe_.T_odom;
  check.covariance = keyframe_.covariance;
  return check;
}

void FrameOdometry::extendLostChain(const std::shared_ptr<const cmhanet::RgbdFrame>& frame,
                                    const std::shared_ptr<const DepthPyramid>& pyramid, double stamp,
                                    const std::string& frame_id) {
  LostChain& chain = *lost_chain_;
  // Constant velocity, as the tracker predicts: frames dropped while lost (the
  // tracker's time is the chain's) make each step longer than a frame's.
  const cmhanet::DenseTrackResult step =
      cmhanet::denseTrack(*pyramid, *chain.newest(), chain.last_relative * chain.velocity, options_.dense);
  if (!step.success) {
    lost_chain_.reset();  // the answer will place the anchor alone, as without a chain
    return;
  }
  chain.velocity = chain.last_relative.inverse() * step.T_target_source;
  chain.last_relative = step.T_target_source;
  chain.last_stamp = stamp;
  if (!needsNewKeyframe(step.T_target_source, step.inlier_fraction)) return;
  if (chain.keyframes.size() >= kMaxLostChainKeyframes) {
    lost_chain_.reset();
    return;
  }
  chain.keyframes.push_back({frame, pyramid, stamp, frame_id, step.T_target_source,
                             step.covariance + stepNoise(step.T_target_source, options_.step_noise)});
  chain.last_relative.setIdentity();
}

void FrameOdometry::setKeyframe(TrackedKeyframe keyframe) {
  keyframe_ = std::move(keyframe);
  recent_poses_[keyframe_.id] = keyframe_.T_odom;
  while (recent_poses_.size() > kRecentKeyframes) recent_poses_.erase(recent_poses_.begin());
}

bool FrameOdometry::needsNewKeyframe(const Eigen::Matrix4d& T_keyframe_frame, double inlier_fraction) const {
  const double angle = cmhanet::rotationErrorDeg(T_keyframe_frame, Eigen::Matrix4d::Identity());
  const double distance = T_keyframe_frame.topRightCorner<3, 1>().norm();
  return distance > options_.keyframe_delta_trans || angle > options_.keyframe_delta_angle_deg ||
         inlier_fraction < options_.keyframe_min_inlier_fraction;
}

GlobalRequest FrameOdometry::makeRequest(GlobalRequest::Kind kind, std::shared_ptr<const cmhanet::RgbdFrame> frame,
                                         std::shared_ptr<const DepthPyramid> pyramid, double stamp,
                                         const std::string& frame_id) const {
  GlobalRequest request;
  request.kind = kind;
  request.generation = generation();
  request.frame = std::move(frame);
  request.pyramid = std::move(pyramid);
  request.stamp = stamp;
  request.frame_id = frame_id;
  return request;
}

void FrameOdometry::startAt(const std::shared_ptr<const DepthPyramid>& pyramid, int valid_pixels, double stamp,
                            OdometryUpdate& update) {
  setKeyframe(TrackedKeyframe{store_.reserveId(), Eigen::Matrix4d::Identity(), Covariance6::Zero(), pyramid});
  last_relative_.setIdentity();
  velocity_.setIdentity();
  last_tracked_ = std::make_pair(stamp, keyframe_.T_odom);
  state_ = TrackingState::Tracking;
  update.state = state_;
  update.success = update.new_keyframe = update.origin = true;
  update.keyframe_id = keyframe_.id;
  update.message = "first frame: odometry origin";
  update.dense.success = true;
  update.dense.inlier_fraction = 1.0;
  update.dense.inliers = valid_pixels;  // every valid pixel is its own partner
}

OdometryUpdate FrameOdometry::track(std::shared_ptr<const cmhanet::RgbdFrame> frame, double stamp,
                                    const std::string& frame_id, const std::optional<Eigen::Matrix4d>& motion_prior) {
  OdometryUpdate update = trackFrame(std::move(frame), stamp, frame_id, motion_prior);
  if (!update.request && !deferred_checks_.empty()) {
    update.request = std::move(deferred_checks_.front());
    deferred_checks_.pop_front();
  }
  return update;
}

OdometryUpdate FrameOdometry::trackFrame(std::shared_ptr<const cmhanet::RgbdFrame> frame, double stamp,
                                         const std::string& frame_id,
                                         const std::optional<Eigen::Matrix4d>& motion_prior) {
  OdometryUpdate update;
  auto start = cmhanet::Clock::now();
  auto pyramid = std::make_shared<const DepthPyramid>(cmhanet::buildDepthPyramid(*frame, options_.dense));
  update.pyramid_seconds = cmhanet::secondsSince(start);
  update.pyramid = pyramid;
  applyInbox();

  const cv::Mat& finest = pyramid->front().vertices;
  cv::Mat z;
  cv::extractChannel(finest, z, 2);
  const int valid = cv::countNonZero(z == z);  // NaN != NaN
  const bool too_little_depth = valid < options_.min_valid_fraction * static_cast<double>(finest.total());
  const std::string depth_problem = "no valid pixel at " + std::to_string(valid) + " of " +
                                    std::to_string(finest.total()) + " (lens covered, too near or too far?)";
  if (too_little_depth && (state_ == TrackingState::Initializing || !keyframe_.pyramid))
    throw cmhanet::InputError("depth", depth_problem + ": cannot start the odometry here");

  if (state_ == TrackingState::Initializing || !keyframe_.pyramid) {
    startAt(pyramid, valid, stamp, update);
    update.request = makeRequest(GlobalRequest::Kind::CheckKeyframe, frame, pyramid, stamp, frame_id);
    update.request->keyframe_id = keyframe_.id;
    return update;
  }

  // Constant velocity (or the guess's motion) while tracking; after a loss, from
  // where it was last seen (or from the relocalised keyframe itself).
  update.keyframe_id = keyframe_.id;
  update.T_odom_keyframe = keyframe_.T_odom;
  if (too_little_depth) {
    lost_chain_.reset();
    state_ = TrackingState::Lost;
    update.state = state_;
    update.message = "tracker lost: " + depth_problem;
    return update;
  }

  if (state_ == TrackingState::Lost && relocalising_ && lost_chain_) {
    update.state = state_;
    // While a relocalisation is out, a frame only every lost_chain_interval: what
    // the tracker leaves of the cores goes to the relocalisation (on a loaded
    // machine, tracking every frame starves it).
    if (stamp - lost_chain_->last_stamp < options_.lost_chain_interval) {
      update.message = "tracker lost: relocalising; frame skipped (lost_chain_interval)";
      return update;
    }
    // Long after a loss, the old keyframe is not tried again: the chain is what the
    // answer will place, and tracking each frame twice halves the rate at which the
    // chain can follow the camera.
    if (stamp - lost_chain_->since > options_.lost_retry_seconds) {
      update.message = "tracker lost: relocalising; frame tracked along the lost chain";
      start = cmhanet::Clock::now();
      extendLostChain(frame, pyramid, stamp, frame_id);
      update.track_seconds = cmhanet::secondsSince(start);
      return update;
    }
  }

  const Eigen::Matrix4d prediction = state_ == TrackingState::Tracking
                                         ? Eigen::Matrix4d(last_relative_ * (motion_prior ? *motion_prior : velocity_))
                                         : last_relative_;
  start = cmhanet::Clock::now();
  update.dense = cmhanet::denseTrack(*pyramid, *keyframe_.pyramid, prediction, options_.dense);
  update.track_seconds = cmhanet::secondsSince(start);

  if (!update.dense.success) {
    state_ = TrackingState::Lost;
    update.state = state_;
    update.message = "tracker lost: " + update.dense.message;
    if (!relocalising_) {
      relocalising_ = true;
      update.request = makeRequest(GlobalRequest::Kind::Relocalise, frame, pyramid, stamp, frame_id);
      update.request->T_odom_frame = last_tracked_ ? last_tracked_->second : keyframe_.T_odom;
      lost_chain_ = LostChain{pyramid, stamp, stamp};
    } else if (lost_chain_) {
      extendLostChain(frame, pyramid, stamp, frame_id);
    }
    return update;
  }

  update.recovered = state_ == TrackingState::Lost;
  const Eigen::Matrix4d& T_kf_frame = update.dense.T_target_source;
  velocity_ = update.recovered ? Eigen::Matrix4d::Identity() : Eigen::Matrix4d(last_relative_.inverse() * T_kf_frame);
  last_relative_ = T_kf_frame;
  state_ = TrackingState::Tracking;
  update.state = state_;
  update.success = true;
  update.message = update.recovered ? "tracking again against keyframe " + std::to_string(keyframe_.id) : "tracked";
  update.T_odom_frame = keyframe_.T_odom * T_kf_frame;
  const Covariance6 step_covariance = update.dense.covariance + stepNoise(T_kf_frame, options_.step_noise);
  update.covariance = composeCovariance(keyframe_.T_odom, keyframe_.covariance, step_covariance);
  if (last_tracked_ && stamp > last_tracked_->first && !update.recovered) {
    const double dt = stamp - last_tracked_->first;
    update.twist = twistBetween(last_tracked_->second, update.T_odom_frame, dt);
    // The keyframe's error is common to consecutive frames and cancels in their
    // difference; what is left is the tracker's noise on this frame (its normal
    // equations, moved into its axes) and the model's noise of the motion since
    // the last frame, over dt^2.
    const Covariance6 Ad = adjoint(T_kf_frame.inverse());
    const Eigen::Matrix4d T_last_now = last_tracked_->second.inverse() * update.T_odom_frame;
    update.twist_covariance =
        (Ad * update.dense.covariance * Ad.transpose() + stepNoise(T_last_now, options_.step_noise)) / (dt * dt);
  }
  last_tracked_ = std::make_pair(stamp, update.T_odom_frame);

  if (needsNewKeyframe(T_kf_frame, update.dense.inlier_fraction)) {
    GlobalRequest check = takeKeyframe(frame, pyramid, stamp, frame_id, update.T_odom_frame, update.covariance);
    // While the keyframes of a placed lost chain wait to be checked (one request per
    // frame), this check queues behind them: checked in order, each against the one
    // before. Holding the keyframe back instead would lose the track under load,
    // the view leaving the last keyframe before the queue has drained.
    if (deferred_checks_.empty())
      update.request = std::move(check);
    else
      deferred_checks_.push_back(std::move(check));
    last_relative_.setIdentity();
    update.new_keyframe = true;
  }
  return update;
}

}  // namespace cmhanet::odometry
