#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/odometry/base_frame.hpp"
#include "cmhanet/odometry/frame_odometry.hpp"
#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/keyframe_store.hpp"
#include "cmhanet/odometry/motion_guess.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;
using namespace cmhanet::odometry;

namespace {

std::shared_ptr<const RgbdFrame> frame(int number) {
  return std::make_shared<const RgbdFrame>(test::shippedFrame(number));
}

// The lens covered: every depth pixel 0.
std::shared_ptr<const RgbdFrame> covered(int number) {
  RgbdFrame f = test::shippedFrame(number);
  f.depth.setTo(0);
  return std::make_shared<const RgbdFrame>(f);
}

Eigen::Matrix4d truth(int first, int number) {
  return test::shippedFrame(first).pose->inverse() * *test::shippedFrame(number).pose;
}

}  // namespace

TEST(FrameOdometry, TracksEveryFrameAndAsksForKeyframeChecks) {
  KeyframeStore store;
  FrameOdometryOptions options;
  options.keyframe_delta_trans = 0.05;
  FrameOdometry odometry(options, store);
  int keyframes = 0, twists = 0, last_id = -1;
  for (int number = 100; number <= 159; ++number) {
    const OdometryUpdate u = odometry.track(frame(number), number / 30.0, "camera");
    ASSERT_TRUE(u.success) << number << ": " << u.message;
    EXPECT_EQ(u.state, TrackingState::Tracking);
    // Within the ground truth's own offset: frames 120-135 carry 1.5 deg of it (see
    // test_replay.py), and this chain settles at most 6.1 cm / 3.0 deg from it (frame 123).
    EXPECT_LT(translationErrorM(u.T_odom_frame, truth(100, number)), 0.08) << number;
    EXPECT_LT(rotationErrorDeg(u.T_odom_frame, truth(100, number)), 4.0) << number;
    if (u.new_keyframe) {
      ++keyframes;
      ASSERT_TRUE(u.request);
      EXPECT_EQ(u.request->kind, GlobalRequest::Kind::CheckKeyframe);
      EXPECT_EQ(u.request->keyframe_id, last_id + 1);  // ids from the store, in order
      last_id = u.request->keyframe_id;
    } else {
      EXPECT_FALSE(u.request) << number;
    }
    if (u.twist) {
      ++twists;
      // 30 Hz hand-held motion: well under 1 m/s and 2 rad/s.
      EXPECT_LT(u.twist->head<3>().norm(), 1.0) << number;
      EXPECT_LT(u.twist->tail<3>().norm(), 2.0) << number;
      EXPECT_GT(u.twist_covariance(0, 0), 0.0) << number;
    }
    if (number > 100) {
      // The covariance means something: positive, and it only grows along the keyframe chain.
      EXPECT_GT(u.covariance(0, 0), 0.0) << number;
      EXPECT_GT(u.covariance(5, 5), 0.0) << number;
    }
  }
  EXPECT_GE(keyframes, 3);
  EXPECT_EQ(twists, 59);
}

namespace {

// Share of the per-axis position errors (odom = the first frame) within 2 sigma of
// the published covariance, over the shipped frames 100-179.
double positionWithin2Sigma(const FrameOdometryOptions& options) {
  KeyframeStore store;
  FrameOdometry odometry(options, store);
  int within = 0, axes = 0;
  for (int number = 100; number <= 179; ++number) {
    const OdometryUpdate u = odometry.track(frame(number), number / 30.0, "camera");
    if (!u.success || number == 100) continue;
    const Eigen::Vector3d e = (u.T_odom_frame * truth(100, number).inverse()).topRightCorner<3, 1>();
    for (int k = 0; k < 3; ++k, ++axes) within += std::abs(e(k)) < 2.0 * std::sqrt(u.covariance(k, k));
  }
  return axes ? double(within) / axes : 0.0;
}

}  // namespace

TEST(PoseUncertainty, StepNoiseGrowsWithTheStep) {
  const StepNoiseModel model;
  const Covariance6 still = stepNoise(Eigen::Matrix4d::Identity(), model);
  EXPECT_NEAR(std::sqrt(still(0, 0)), model.trans_m, 1e-12);
  EXPECT_NEAR(std::sqrt(still(5, 5)), model.rot_rad, 1e-12);
  EXPECT_EQ(still(0, 1), 0.0);
  const Eigen::Matrix4d step = test::makeTransform(10, {0, 0, 1}, {0.1, 0, 0});
  const Covariance6 moved = stepNoise(step, model);
  const double angle = 10.0 * M_PI / 180.0;
  EXPECT_NEAR(std::sqrt(moved(1, 1)), model.trans_m + 0.1 * model.trans_per_m + angle * model.trans_per_rad, 1e-9);
  EXPECT_NEAR(std::sqrt(moved(3, 3)), model.rot_rad + angle * model.rot_per_rad, 1e-9);
}

TEST(PoseUncertainty, PositionCovarianceGrowsWithRotationUncertaintyAndDistance) {
  // 2 m along x with only yaw uncertain: the position is uncertain along y, by 2 m per radian.
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(0, 3) = 2.0;
  odometry::Covariance6 left = odometry::Covariance6::Zero();
  left(5, 5) = 0.01;
  const odometry::Covariance6 C = odometry::positionCovariance(T, left);
  EXPECT_NEAR(C(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(C(1, 1), 4 * 0.01, 1e-12);
  EXPECT_NEAR(C(2, 2), 0.0, 1e-12);
  EXPECT_NEAR(C(1, 5), 2 * 0.01, 1e-12);
  EXPECT_NEAR(C(5, 5), 0.01, 1e-12);
  // At the origin the two conventions agree.
  EXPECT_TRUE(odometry::positionCovariance(Eigen::Matrix4d::Identity(), left).isApprox(left));
}

TEST(FrameOdometry, CovarianceIsOfTheSizeOfTheError) {
  // With the step noise model (fitted on the training rooms, pose_uncertainty.hpp;
  // doc/decisions/odometry-covariance.md) most errors fall within 2 sigma. The
  // tracker's normal equations alone put sigma at a fraction of a millimetre,
  // and almost no error within it: what a filter fusing odom would be misled by.
  FrameOdometryOptions options;
  EXPECT_GT(positionWithin2Sigma(options), 0.7);
  options.step_noise = {0, 0, 0, 0, 0};
  EXPECT_LT(positionWithin2Sigma(options), 0.3);
}

TEST(FrameOdometry, LostOnCoveredLensAsksOnceToRelocaliseAndAppliesTheAnswer) {
  KeyframeStore store;
  FrameOdometry odometry(FrameOdometryOptions{}, store);
  const OdometryUpdate first = odometry.track(frame(100), 0.0, "camera");
  ASSERT_TRUE(first.success && first.request);
  ASSERT_TRUE(odometry.track(frame(101), 0.033, "camera").success);

  const OdometryUpdate lost = odometry.track(covered(102), 0.066, "camera");
  EXPECT_FALSE(lost.success);
  EXPECT_EQ(lost.state, TrackingState::Lost);
  EXPECT_NE(lost.message.find("no valid pixel"), std::string::npos) << lost.message;
  EXPECT_FALSE(lost.request);  // nothing to relocalise with

  // A frame from elsewhere (frame 170 upside down): lost, and asks to relocalise.
  RgbdFrame turned = test::shippedFrame(170);
  cv::rotate(turned.depth, turned.depth, cv::ROTATE_180);
  const OdometryUpdate elsewhere = odometry.track(std::make_shared<const RgbdFrame>(turned), 0.1, "camera");
  EXPECT_FALSE(elsewhere.success);
  ASSERT_TRUE(elsewhere.request) << elsewhere.message;
  EXPECT_EQ(elsewhere.request->kind, GlobalRequest::Kind::Relocalise);
  // One request in flight: the next lost frame does not ask again.
  EXPECT_FALSE(odometry.track(std::make_shared<const RgbdFrame>(turned), 0.133, "camera").request);
  // No answer found: the next lost frame asks again.
  odometry.relocalised(odometry.generation(), std::nullopt);
  EXPECT_TRUE(odometry.track(std::make_shared<const RgbdFrame>(turned), 0.166, "camera").request);

  // The global thread relocalised frame 140 at its true pose: frames from there track.
  auto pyramid = std::make_shared<const DepthPyramid>(buildDepthPyramid(test::shippedFrame(140)));
  odometry.relocalised(odometry.generation(), FrameOdometry::Relocalisation{7, truth(100, 140), {}, pyramid});
  const OdometryUpdate back = odometry.track(frame(141), 0.2, "camera");
  ASSERT_TRUE(back.success) << back.message;
  EXPECT_TRUE(back.recovered);
  EXPECT_EQ(back.keyframe_id, 7);
  EXPECT_LT(translationErrorM(back.T_odom_frame, truth(100, 141)), 0.03);
}

namespace {

// Shipped frame `number` seen by a camera rolled 180 degrees about its axis (depth and
// colour turned): the tracker cannot follow from an upright keyframe to it.
std::shared_ptr<const RgbdFrame> upsideDown(int number) {
  RgbdFrame f = test::shippedFrame(number);
  cv::rotate(f.depth, f.depth, cv::ROTATE_180);
  cv::rotate(f.color, f.color, cv::ROTATE_180);
  return std::make_shared<const RgbdFrame>(f);
}

// Pose in the first frame's axes of the rolled camera at `number` (principal point
// at the centre to a pixel: the roll is about the optical axis).
Eigen::Matrix4d upsideDownTruth(int first, int number) {
  return truth(first, number) * test::makeTransform(180.0, {0, 0, 1}, {0, 0, 0});
}

}  // namespace

TEST(FrameOdometry, FramesWhileRelocalisingAreChainedToTheAnswer) {
  struct Variant {
    double keyframe_step;  // 1 m: the chain on its anchor; 2 cm: taking keyframes of its own; 5 mm: many
    double retry_seconds;  // each lost frame also tried against the old keyframe for this long
    double chain_interval;
  };
  for (const Variant variant :
       {Variant{1.0, 0.5, 0.0}, Variant{0.02, 0.5, 0.08}, Variant{0.02, 0.0, 0.05}, Variant{0.005, 0.5, 0.0}}) {
    const double keyframe_step = variant.keyframe_step;
    SCOPED_TRACE(testing::Message() << keyframe_step << " m, retry " << variant.retry_seconds << " s");
    KeyframeStore store;
    FrameOdometryOptions options;
    options.lost_retry_seconds = variant.retry_seconds;
    options.lost_chain_interval = variant.chain_interval;
    options.keyframe_delta_trans = keyframe_step;
    options.keyframe_delta_angle_deg = keyframe_step > 0.5 ? 90.0 : 10.0;
    options.keyframe_min_inlier_fraction = 0.0;
    FrameOdometry odometry(options, store);
    ASSERT_TRUE(odometry.track(frame(100), 0.0, "camera").success);
    ASSERT_TRUE(odometry.track(frame(101), 0.033, "camera").success);
    const OdometryUpdate lost = odometry.track(upsideDown(150), 0.066, "camera");
    ASSERT_FALSE(lost.success);
    ASSERT_TRUE(lost.request && lost.request->kind == GlobalRequest::Kind::Relocalise) << lost.message;
    // The camera moves on while the global thread works: lost, no pose, nothing asked.
    int skipped = 0;
    for (int number = 151; number <= 162; ++number) {
      const OdometryUpdate u = odometry.track(upsideDown(number), 0.066 + (number - 150) / 30.0, "camera");
      EXPECT_FALSE(u.success) << number;
      EXPECT_FALSE(u.request) << number;
      skipped += u.message.find("skipped") != std::string::npos;
    }
    // A frame within chain_interval of the chain's last is skipped: at 30 Hz every
    // other one at 0.05 s, two of three at 0.08 s.
    EXPECT_EQ(skipped, variant.chain_interval == 0.0 ? 0 : variant.chain_interval < 0.06 ? 6 : 8);
    // The answer places frame 150; frame 163 follows from the frames tracked since.
    odometry.relocalised(odometry.generation(),
                         FrameOdometry::Relocalisation{7, upsideDownTruth(100, 150), {}, lost.request->pyramid});
    const OdometryUpdate back = odometry.track(upsideDown(163), 0.5, "camera");
    ASSERT_TRUE(back.success) << back.message;
    EXPECT_TRUE(back.recovered);
    EXPECT_LT(translationErrorM(back.T_odom_frame, upsideDownTruth(100, 163)), 0.03);
    EXPECT_LT(rotationErrorDeg(back.T_odom_frame, upsideDownTruth(100, 163)), 2.0);
    if (keyframe_step > 0.5) {
      EXPECT_EQ(back.keyframe_id, 7);
      EXPECT_FALSE(back.request);
    } else {
      // Keyframes of the chain's own, each sent to be checked against the one
      // before it (the first against the relocalised one), one per frame.
      EXPECT_NE(back.keyframe_id, 7);
      EXPECT_GT(back.covariance(0, 0), 0.0);
      std::vector<GlobalRequest> checks;
      if (back.request) checks.push_back(*back.request);
      int taken_while_checks_wait = 0;
      for (int number = 164; number <= 179; ++number) {
        const OdometryUpdate u = odometry.track(upsideDown(number), 0.5 + (number - 163) / 30.0, "camera");
        ASSERT_TRUE(u.success) << number << ": " << u.message;
        if (!u.request) continue;
        // The tracker takes keyframes as usual while the chain's checks drain
        // (their ids are at most frame 163's keyframe); its own queue behind
        // them (holding them back would lose the track under load).
        taken_while_checks_wait += u.new_keyframe && u.request->keyframe_id <= back.keyframe_id;
        checks.push_back(*u.request);
      }
      ASSERT_GE(checks.size(), 2u);
      // With a keyframe every frame or two, the chain's checks take longer to drain
      // than the tracker takes to need a keyframe.
      if (keyframe_step < 0.01) EXPECT_GT(taken_while_checks_wait, 0);
      // Every keyframe in order, each against the one before it: the chain's from
      // the relocalised one, then those the tracker took since.
      int previous = 7;
      bool reached = false;
      for (const GlobalRequest& check : checks) {
        EXPECT_EQ(check.kind, GlobalRequest::Kind::CheckKeyframe);
        EXPECT_EQ(check.previous_id, previous);
        previous = check.keyframe_id;
        reached = reached || previous == back.keyframe_id;
      }
      EXPECT_TRUE(reached);
    }
  }
}

TEST(FrameOdometry, RefusesToStartWithoutDepth) {
  KeyframeStore store;
  FrameOdometry odometry(FrameOdometryOptions{}, store);
  EXPECT_THROW(odometry.track(covered(100), 0.0, "camera"), InputError);
  EXPECT_EQ(odometry.state(), TrackingState::Initializing);
  EXPECT_TRUE(odometry.track(frame(100), 0.033, "camera").new_keyframe);
}

TEST(FrameOdometry, CorrectionMovesTheKeyframeAndWhatWasTrackedFromIt) {
  KeyframeStore store;
  FrameOdometryOptions options;
  options.keyframe_delta_trans = 0.0;  // every frame a keyframe
  FrameOdometry odometry(options, store);
  odometry.track(frame(100), 0.0, "camera");
  const OdometryUpdate second = odometry.track(frame(101), 0.033, "camera");
  ASSERT_TRUE(second.new_keyframe && second.request);
  const Eigen::Matrix4d tracked = second.request->T_odom_previous.inverse() * second.request->T_odom_frame;
  const Eigen::Matrix4d shifted = test::makeTransform(0.0, {0, 0, 1}, {0.02, 0, 0}) * tracked;
  odometry.correctKeyframe(odometry.generation(), second.request->keyframe_id, tracked, shifted);
  const OdometryUpdate third = odometry.track(frame(102), 0.066, "camera");
  ASSERT_TRUE(third.success);
  // Keyframe 1 moved 2 cm along x in keyframe 0's axes (= odom); frame 102 with it.
  EXPECT_NEAR(third.T_odom_keyframe(0, 3) - second.T_odom_frame(0, 3), 0.02, 1e-9);
  // A stale answer (before a reset) is dropped.
  const uint64_t before = odometry.generation();
  odometry.reset();
  odometry.correctKeyframe(before, 0, tracked, shifted);
  EXPECT_TRUE(odometry.track(frame(103), 0.1, "camera").new_keyframe);  // the new origin
}

TEST(KeyframeRegistration, ChecksKeyframesAndRelocalisesAgainstTheStore) {
  const Registrar registrar;  // classical: the network's checks run in the rostest
  KeyframeStore store;
  FrameOdometryOptions options;
  options.keyframe_delta_trans = 0.05;
  FrameOdometry odometry(options, store);
  KeyframeRegistration global(registrar, store);
  int checked = 0;
  std::vector<GlobalRequest> requests;
  for (int number = 100; number <= 150; ++number) {
    const OdometryUpdate u = odometry.track(frame(number), number / 30.0, "camera");
    ASSERT_TRUE(u.success) << number;
    if (u.request) requests.push_back(*u.request);
  }
  ASSERT_GE(requests.size(), 4u);
  // The newest keyframe's check still waits (as on a loaded machine).
  const GlobalRequest unchecked = requests.back();
  requests.pop_back();
  for (const GlobalRequest& request : requests) {
    const KeyframeCheck check = global.check(request);
    EXPECT_TRUE(check.stored) << check.message;
    if (check.previous_id < 0) continue;
    ++checked;
    // The shipped frames are easy: FPFH + RANSAC + ICP finds the same step as the tracker.
    EXPECT_TRUE(check.registered) << request.keyframe_id << ": " << check.message;
    EXPECT_FALSE(check.disagrees) << request.keyframe_id << ": " << check.disagreement_m << " m";
    // Confirmed by the tracked step, the answer is not probed for uniqueness.
    EXPECT_TRUE(std::isnan(check.result.rival_fitness_ratio)) << request.keyframe_id;
  }
  EXPECT_GE(checked, 2);
  EXPECT_EQ(static_cast<int>(store.size()), checked + 1);

  GlobalRequest lost;
  lost.kind = GlobalRequest::Kind::Relocalise;
  lost.frame = frame(152);
  lost.T_odom_frame = truth(100, 150);
  const RelocalisationAttempt found = global.relocalise(lost);
  ASSERT_TRUE(found.success) << found.message;
  EXPECT_LT(translationErrorM(found.T_odom_frame, truth(100, 152)), 0.08);
  EXPECT_EQ(static_cast<int>(store.size()), checked + 2);  // the relocalised frame is a keyframe now

  EXPECT_EQ(found.prepared_now, 1);

  // The check thread, behind, prepares the waiting keyframe ahead of its check (once).
  EXPECT_TRUE(global.prepareAhead(unchecked));
  EXPECT_FALSE(global.prepareAhead(unchecked));
  // Given it, the relocalisation tries it first, at its tracked pose, without preparing it again...
  const RelocalisationAttempt first = global.relocalise(lost, &unchecked);
  ASSERT_TRUE(first.success) << first.message;
  EXPECT_EQ(first.matched_id, unchecked.keyframe_id);
  EXPECT_EQ(first.tried, 1);
  EXPECT_EQ(first.prepared_now, 1);
  // ... and a second one (the first's preparation kept for the check) neither.
  EXPECT_EQ(global.relocalise(lost, &unchecked).prepared_now, 1);
  EXPECT_LT(translationErrorM(first.T_odom_frame, truth(100, 152)), 0.08);
  // ... and its check, when it comes, stores it as usual.
  const KeyframeCheck late = global.check(unchecked);
  EXPECT_TRUE(late.stored && late.registered) << late.message;
  EXPECT_EQ(static_cast<int>(store.size()), checked + 5);
  EXPECT_FALSE(global.prepareAhead(unchecked));  // stored now
  // Unprepared, the waiting keyframe is prepared by the relocalisation itself.
  GlobalRequest waiting = unchecked;
  waiting.keyframe_id = store.reserveId();
  const RelocalisationAttempt both = global.relocalise(lost, &waiting);
  EXPECT_TRUE(both.success) << both.message;
  EXPECT_EQ(both.prepared_now, 2);

  lost.frame = covered(152);
  const RelocalisationAttempt refused = global.relocalise(lost);
  EXPECT_FALSE(refused.success);
  EXPECT_FALSE(refused.message.empty());
}

TEST(KeyframeRegistration, CorrectsATrackedStepTheFramesDoNotSupport) {
  const Registrar registrar;
  KeyframeStore store;
  KeyframeRegistration global(registrar, store);
  GlobalRequest first;
  first.keyframe_id = 0;
  first.frame = frame(100);
  first.T_odom_frame = truth(100, 100);
  ASSERT_TRUE(global.check(first).stored);
  // Frame 120 handed over with a tracked pose 30 deg and 40 cm off: ICP from it
  // cannot come back, so the frames support only the global answer, which wins.
  GlobalRequest second;
  second.keyframe_id = 1;
  second.previous_id = 0;
  second.frame = frame(120);
  second.T_odom_previous = first.T_odom_frame;
  second.T_odom_frame = truth(100, 120) * test::makeTransform(30, {0, 1, 0}, {0.4, 0, 0});
  const KeyframeCheck check = global.check(second);
  ASSERT_TRUE(check.registered) << check.message;
  EXPECT_TRUE(check.disagrees);
  EXPECT_FALSE(check.tracked_supported) << check.message;
  EXPECT_EQ(check.result.rival_fitness_ratio, 0.0);  // about to correct: probed, the only pose
  EXPECT_LT(translationErrorM(check.T_odom_keyframe, truth(100, 120)), 0.05);
  EXPECT_LT(rotationErrorDeg(check.T_odom_keyframe, truth(100, 120)), 2.0);
}

TEST(KeyframeStore, EvictsOldestAndKeepsIds) {
  KeyframeStore store(2);
  const int a = store.add({});
  const int b = store.add({});
  const int c = store.add({});
  EXPECT_EQ(store.size(), 2u);
  EXPECT_FALSE(store.get(a));
  EXPECT_TRUE(store.get(b));
  EXPECT_EQ(store.get(c)->id, c);
  EXPECT_TRUE(store.nearestWithPose(Eigen::Matrix4d::Identity(), 5).empty());  // none of them has a pose
  store.clear();
  EXPECT_EQ(store.size(), 0u);
  EXPECT_FALSE(store.get(b));
}

TEST(KeyframeStore, AKeyframeIsKeptForLaterOnceANewerOneComes) {
  // The store's `older` (Registrar::forStorage in the node) is applied to each
  // keyframe once, when the next one is added: the newest stays as it came.
  int calls = 0;
  KeyframeStore store(3, [&calls](const std::shared_ptr<const cmhanet::PreparedFrame>& frame) {
    ++calls;
    auto kept = std::make_shared<cmhanet::PreparedFrame>(*frame);
    kept->timings.push_back({"kept for later", 0.0});
    return std::shared_ptr<const cmhanet::PreparedFrame>(kept);
  });
  const auto frame = [] { return std::make_shared<const cmhanet::PreparedFrame>(); };
  Keyframe first;
  first.frame = frame();
  const auto first_frame = first.frame;
  const int a = store.add(first);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(store.get(a)->frame, first_frame);
  Keyframe second;
  second.frame = frame();
  const int b = store.add(second);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(store.get(a)->frame->timings.size(), 1u);
  EXPECT_TRUE(store.get(b)->frame->timings.empty());
  EXPECT_TRUE(first_frame->timings.empty());  // a caller's copy is not changed
  Keyframe third;
  third.frame = frame();
  store.add(third);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(store.get(a)->frame->timings.size(), 1u);  // once only
  EXPECT_EQ(store.get(b)->frame->timings.size(), 1u);
}

TEST(BaseFrameOdometry, MovesCameraMotionOntoTheBase) {
  // base_link <- optical: optical z (forward) is base x, optical y (down) is -base z.
  Eigen::Matrix4d T_base_camera = Eigen::Matrix4d::Identity();
  T_base_camera.topLeftCorner<3, 3>() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T_base_camera.topRightCorner<3, 1>() << 0.1, 0.0, 0.5;
  BaseFrameOdometry base;
  base.setInitialPose(poseFromXyzRpy(1.0, 2.0, 0.0, 0.0, 0.0, M_PI / 2));
  OdometryUpdate first;
  first.origin = first.success = true;
  EXPECT_TRUE(base.toBase(first, T_base_camera).T_odom_base.isApprox(poseFromXyzRpy(1.0, 2.0, 0.0, 0, 0, M_PI / 2)));

  // The camera moves 0.2 m along its optical axis: the base moves 0.2 m forward,
  // which the initial yaw of 90 deg turns into +y in odom.
  OdometryUpdate moved;
  moved.success = true;
  moved.T_odom_frame.topRightCorner<3, 1>() << 0.0, 0.0, 0.2;
  moved.covariance = Covariance6::Identity() * 1e-4;
  moved.twist = Eigen::Matrix<double, 6, 1>();
  *moved.twist << 0.0, 0.0, 0.5, 0.0, 0.0, 0.0;  // 0.5 m/s along optical z
  const BasePose pose = base.toBase(moved, T_base_camera);
  EXPECT_NEAR(pose.T_odom_base(0, 3), 1.0, 1e-9);
  EXPECT_NEAR(pose.T_odom_base(1, 3), 2.2, 1e-9);
  EXPECT_NEAR(pose.T_odom_base(2, 3), 0.0, 1e-9);
  ASSERT_TRUE(pose.twist);
  EXPECT_NEAR((*pose.twist)(0), 0.5, 1e-9);  // forward in the base frame
  EXPECT_NEAR(pose.twist->tail<3>().norm(), 0.0, 1e-9);
  // Rotation variance is kept under the change of axes; the position's grows by the
  // lever arm of that rotation about the odom origin (the camera starts 2.2 m from it).
  const double rotation = pose.covariance.bottomRightCorner<3, 3>().trace();
  const double position = pose.covariance.topLeftCorner<3, 3>().trace();
  EXPECT_NEAR(rotation, 3e-4, 1e-12);
  EXPECT_GT(position, 3e-4);
}

// A jump constant velocity cannot bridge (frames 101 -> 150, e.g. a robot that
// turned while frames were lost in transit) is tracked from another odometry's
// guess of the motion (guess_frame_id), and the guess is only a start: a guess
// 2 cm / 1 deg off still ends at the truth.
TEST(FrameOdometry, AMotionGuessBridgesAJumpConstantVelocityCannot) {
  const auto run = [](const std::optional<Eigen::Matrix4d>& prior) {
    KeyframeStore store;
    FrameOdometryOptions options;
    options.keyframe_delta_trans = 10.0;  // one keyframe: the jump is tracked against frame 100
    options.keyframe_delta_angle_deg = 180.0;
    options.keyframe_min_inlier_fraction = 0.0;
    FrameOdometry odometry(options, store);
    odometry.track(frame(100), 100 / 30.0, "camera");
    EXPECT_TRUE(odometry.track(frame(101), 101 / 30.0, "camera").success);
    return odometry.track(frame(150), 150 / 30.0, "camera", prior);
  };
  const OdometryUpdate blind = run(std::nullopt);
  EXPECT_TRUE(!blind.success || translationErrorM(blind.T_odom_frame, truth(100, 150)) > 0.1)
      << "constant velocity bridged the jump: the test needs a longer one";
  Eigen::Matrix4d off = Eigen::Matrix4d::Identity();
  off.topLeftCorner<3, 3>() = Eigen::AngleAxisd(1.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  off(0, 3) = 0.02;
  const OdometryUpdate guessed = run(Eigen::Matrix4d(truth(101, 150) * off));
  ASSERT_TRUE(guessed.success) << guessed.message;
  // The bounds of the frame-by-frame run above: the ground truth's own offset on these frames.
  EXPECT_LT(translationErrorM(guessed.T_odom_frame, truth(100, 150)), 0.08);
  EXPECT_LT(rotationErrorDeg(guessed.T_odom_frame, truth(100, 150)), 4.0);
}

TEST(MotionGuess, CameraMotionFromTheGuessedBaseAndTheCorrectionCloseTheChain) {
  const Eigen::Matrix4d T_base_camera = poseFromXyzRpy(0.1, 0.0, 0.5, -M_PI / 2, 0.0, -M_PI / 2);
  const Eigen::Matrix4d A = poseFromXyzRpy(1.0, 2.0, 0.0, 0.0, 0.0, 0.3);
  const Eigen::Matrix4d B = poseFromXyzRpy(1.5, 2.2, 0.0, 0.0, 0.0, 0.5);
  MotionGuess guess;
  EXPECT_FALSE(guess.cameraMotion(A, T_base_camera));
  const std::optional<Eigen::Matrix4d> motion = guess.cameraMotion(B, T_base_camera);
  ASSERT_TRUE(motion);
  // The camera moved as the base did, seen from the camera.
  EXPECT_LT((A * T_base_camera * *motion - B * T_base_camera).norm(), 1e-12);
  guess.forget();
  EXPECT_FALSE(guess.cameraMotion(A, T_base_camera));
  // odom -> guess -> base composes to the tracked base pose.
  const Eigen::Matrix4d T_odom_base = poseFromXyzRpy(0.3, -0.1, 0.0, 0.0, 0.0, 0.1);
  EXPECT_LT((MotionGuess::correction(T_odom_base, B) * B - T_odom_base).norm(), 1e-12);
}
