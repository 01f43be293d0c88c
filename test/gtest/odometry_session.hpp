#pragma once
// One run of the odometry over shipped frames with its global work in sequence
// (the node's parts: tracker, keyframe checks, loop closing), for the tests of
// loop closing and maps.
#include <map>
#include <memory>
#include <vector>

#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/loop_closure.hpp"
#include "cmhanet/odometry/sequential_global.hpp"
#include "test_helpers.hpp"

namespace cmhanet::test {

/// Its keyframes keep their frames (a map can be saved); its store holds `stored` keyframes.
struct OdometrySession {
  OdometrySession(const Registrar& registrar, size_t stored)
      : store(stored, [&registrar](const auto& f) { return registrar.forStorage(f); }),
        odometry(odometry::FrameOdometryOptions{}, store),
        keyframes(registrar, store,
                  [] {
                    odometry::KeyframeRegistrationOptions o;
                    o.keep_sources = true;
                    return o;
                  }()),
        loops(registrar, store),
        global(keyframes, &loops, odometry) {}

  /// Tracks the shipped frames `numbers` in that order at 30 Hz; every one must be tracked.
  void run(const std::vector<int>& numbers) {
    for (size_t k = 0; k < numbers.size(); ++k) {
      auto f = std::make_shared<const RgbdFrame>(shippedFrame(numbers[k]));
      const odometry::OdometryUpdate u = odometry.track(f, k / 30.0, "camera");
      ASSERT_TRUE(u.success) << numbers[k] << ": " << u.message;
      if (!u.request) continue;
      truth[u.request->keyframe_id] = *f->pose;
      global.serve(*u.request);
    }
  }

  odometry::KeyframeStore store;
  odometry::FrameOdometry odometry;
  odometry::KeyframeRegistration keyframes;
  odometry::LoopClosure loops;
  odometry::SequentialGlobal global;
  std::map<int, Eigen::Matrix4d> truth;  ///< keyframe id -> its frame's ground truth
};

}  // namespace cmhanet::test
