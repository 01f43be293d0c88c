#include "cmhanet/odometry/sequential_global.hpp"

namespace cmhanet::odometry {

void SequentialGlobal::serve(const GlobalRequest& request) {
  if (request.kind == GlobalRequest::Kind::CheckKeyframe) {
    const KeyframeCheck check = keyframes_.check(request);
    if (check.disagrees)
      odometry_.correctKeyframe(request.generation, check.keyframe_id, check.T_previous_tracked,
                                check.T_previous_keyframe);
    if (loops_ && check.stored) {
      loops_->addKeyframe(check, request.stamp);
      loops_->search(check.keyframe_id);
    }
    return;
  }
  const RelocalisationAttempt attempt = keyframes_.relocalise(request);
  std::optional<FrameOdometry::Relocalisation> found;
  if (attempt.success) {
    ++relocalisations_;
    found = FrameOdometry::Relocalisation{attempt.keyframe_id, attempt.T_odom_frame, attempt.result.covariance,
                                          request.pyramid};
    if (loops_) loops_->addRelocalisation(attempt, request.stamp);
  }
  odometry_.relocalised(request.generation, found);
}

}  // namespace cmhanet::odometry
