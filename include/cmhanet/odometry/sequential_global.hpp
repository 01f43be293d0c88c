#pragma once
// The node's global threads (keyframe checks, relocalisations, loop closing) run
// in sequence: the answer to a frame's request reaches the odometry before the
// next frame. The same answers as the node without its timing, for the offline
// tools and the tests. ROS-free.
#include "cmhanet/odometry/frame_odometry.hpp"
#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/loop_closure.hpp"

namespace cmhanet::odometry {

class SequentialGlobal {
 public:
  /// `loops` may be null: no loop closing.
  SequentialGlobal(KeyframeRegistration& keyframes, LoopClosure* loops, FrameOdometry& odometry)
      : keyframes_(keyframes), loops_(loops), odometry_(odometry) {}

  /// Serves one request of FrameOdometry::track as the node's threads would.
  void serve(const GlobalRequest& request);
  int relocalisations() const { return relocalisations_; }

 private:
  KeyframeRegistration& keyframes_;
  LoopClosure* loops_;
  FrameOdometry& odometry_;
  int relocalisations_ = 0;
};

}  // namespace cmhanet::odometry
