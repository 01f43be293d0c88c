#include "cmhanet/odometry/keyframe_registration.hpp"

#include "cmhanet/core/errors.hpp"
#include "cmhanet/registration/metrics.hpp"

namespace cmhanet::odometry {

KeyframeRegistration::KeyframeRegistration(const cmhanet::Registrar& registrar, KeyframeStore& store,
                                           KeyframeRegistrationOptions options)
    : registrar_(registrar), store_(store), options_(options) {}

bool KeyframeRegistration::farApart(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) const {
  return cmhanet::posesApart(a, b, options_.max_disagreement_deg, options_.max_disagreement_m);
}

std::shared_ptr<const cmhanet::PreparedFrame> KeyframeRegistration::prepared(const GlobalRequest& keyframe, Early early,
                                                                             bool* now) {
  const EarlyKey key{keyframe.generation, keyframe.keyframe_id};
  if (now) *now = false;
  {
    std::lock_guard<std::mutex> lock(prepared_early_mutex_);
    const auto found = prepared_early_.find(key);
    if (found != prepared_early_.end()) {
      auto frame = found->second;
      if (early == Early::Take) prepared_early_.erase(found);
      return frame;
    }
  }
  if (now) *now = true;
  auto frame = std::make_shared<const cmhanet::PreparedFrame>(registrar_.prepare(*keyframe.frame));
  if (early == Early::Keep) {
    std::lock_guard<std::mutex> lock(prepared_early_mutex_);
    prepared_early_.emplace(key, frame);
  }
  return frame;
}

bool KeyframeRegistration::prepareAhead(const GlobalRequest& keyframe) {
  if (!keyframe.frame || store_.get(keyframe.keyframe_id)) return false;
  try {
    bool now = false;
    prepared(keyframe, Early::Keep, &now);
    return now;
  } catch (const cmhanet::InputError&) {
    return false;  // its check will say why
  }
}

KeyframeCheck KeyframeRegistration::check(const GlobalRequest& request) {
  KeyframeCheck check;
  check.keyframe_id = request.keyframe_id;
  check.previous_id = request.previous_id;
  check.T_previous_tracked = request.T_odom_previous.inverse() * request.T_odom_frame;
  check.T_previous_keyframe = check.T_previous_tracked;
  check.T_odom_keyframe = request.T_odom_frame;
  Keyframe keyframe{request.keyframe_id, request.stamp, request.frame_id, nullptr, std::nullopt};
  {
    // Checks run in order: what was prepared early for keyframes before this one
    // (a reset dropped their checks) is not needed any more.
    std::lock_guard<std::mutex> lock(prepared_early_mutex_);
    prepared_early_.erase(prepared_early_.begin(),
                          prepared_early_.lower_bound({request.generation, request.keyframe_id}));
  }
  try {
    keyframe.frame = prepared(request, Early::Take);
  } catch (const cmhanet::InputError& e) {
    check.message = std::string("keyframe cannot be prepared for global registration: ") + e.what();
    return check;
  }
  const auto previous = request.previous_id >= 0 ? store_.get(request.previous_id) : std::nullopt;
  if (previous && previous->T_odom_keyframe) {
    check.T_odom_previous = *previous->T_odom_keyframe;
    // An answer that agrees with the tracked step is confirmed by it (two
    // independent estimates); only one that would correct it must first show that
    // it is the only pose the frames support (the uniqueness check, its ICP
    // restarts the dearest part of a check). A network answer rejected so goes to
    // the classical fallback, whose own answer is waived or checked alike.
    const cmhanet::UniquenessWaiver tracked_step{check.T_previous_tracked, options_.max_disagreement_deg,
                                                 options_.max_disagreement_m};
    check.result =
        registrar_.align(*keyframe.frame, *previous->frame, nullptr, registrar_.options().cross_check, &tracked_step);
    check.registered = check.result.success;
    check.disagreement_m = cmhanet::translationErrorM(check.result.T_target_source, check.T_previous_tracked);
    check.disagreement_deg = cmhanet::rotationErrorDeg(check.result.T_target_source, check.T_previous_tracked);
    check.disagrees = check.registered && tracked_step.needsCheck(check.result.T_target_source);
    if (check.disagrees) {
      // Two answers. Judge the tracked step by the same success test (ICP from
      // it, against the same matches) before trusting the global one: when the
      // frames support both (a floor or wall that fits either way, a repeated
      // structure), the tracker, which followed the motion frame by frame, keeps it.
      const cmhanet::RegistrationResult tracked =
          registrar_.refine(*keyframe.frame, *previous->frame, check.T_previous_tracked);
      check.tracked_supported = tracked.success && farApart(tracked.T_target_source, check.result.T_target_source);
    }
    if (check.disagrees && options_.correct && !check.tracked_supported)
      check.T_previous_keyframe = check.result.T_target_source;
    // The stored chain follows the stored previous keyframe, so that a correction
    // made there carries on to this one.
    check.T_odom_keyframe = check.T_odom_previous * check.T_previous_keyframe;
    check.message = !check.registered ? "not verified: " + check.result.message
                    : check.disagrees && check.tracked_supported
                        ? "global registration disagrees with the tracked step, which the frames support as well: "
                          "kept the tracked step"
                    : check.disagrees ? "global registration disagrees with the tracked step"
                                      : "global registration agrees with the tracked step";
  } else {
    check.message = request.previous_id < 0 ? "first keyframe" : "previous keyframe is no longer stored";
  }
  keyframe.T_odom_keyframe = check.T_odom_keyframe;
  if (options_.keep_sources) keyframe.keepSource(*request.frame);
  store_.add(std::move(keyframe));
  check.stored = true;
  return check;
}

double RelocalisationAttempt::seconds() const { return cmhanet::totalSeconds(timings); }

RelocalisationAttempt KeyframeRegistration::relocalise(const GlobalRequest& request, const GlobalRequest* unchecked) {
  RelocalisationAttempt attempt;
  std::shared_ptr<const cmhanet::PreparedFrame> frame;
  try {
    frame = std::make_shared<const cmhanet::PreparedFrame>(registrar_.prepare(*request.frame));
  } catch (const cmhanet::InputError& e) {
    attempt.message = std::string("frame cannot be relocalised: ") + e.what();
    return attempt;
  }
  attempt.timings = frame->timings;
  attempt.prepared_now = 1;
  std::vector<Keyframe> candidates;
  if (unchecked && !store_.get(unchecked->keyframe_id)) {
    try {
      bool now = false;
      auto early = prepared(*unchecked, Early::Keep, &now);
      if (now) {  // else prepared ahead, before this attempt
        ++attempt.prepared_now;
        cmhanet::accumulateTimings(attempt.timings, early->timings);
      }
      candidates.push_back(
          {unchecked->keyframe_id, unchecked->stamp, unchecked->frame_id, early, unchecked->T_odom_frame});
    } catch (const cmhanet::InputError&) {
      // its check will say why; the stored keyframes are tried
    }
  }
  for (Keyframe& stored : store_.nearestWithPose(request.T_odom_frame, options_.relocalise_candidates))
    candidates.push_back(std::move(stored));
  for (const Keyframe& candidate : candidates) {
    ++attempt.tried;
    attempt.result = registrar_.align(*frame, *candidate.frame);
    attempt.matched_id = candidate.id;
    attempt.matched_stamp = candidate.stamp;
    cmhanet::accumulateTimings(attempt.timings, attempt.result.timings);
    if (!attempt.result.success) continue;
    attempt.success = true;
    attempt.T_odom_matched = *candidate.T_odom_keyframe;
    attempt.T_odom_frame = attempt.T_odom_matched * attempt.result.T_target_source;
    Keyframe relocalised{-1, request.stamp, request.frame_id, frame, attempt.T_odom_frame};
    if (options_.keep_sources) relocalised.keepSource(*request.frame);
    attempt.keyframe_id = store_.add(std::move(relocalised));
    attempt.message = "relocalised against keyframe " + std::to_string(candidate.id);
    return attempt;
  }
  attempt.message = attempt.tried == 0 ? "no keyframe with a pose to relocalise against"
                                       : "no match among " + std::to_string(attempt.tried) +
                                             " keyframes (last: " + attempt.result.message + ")";
  return attempt;
}

}  // namespace cmhanet::odometry
