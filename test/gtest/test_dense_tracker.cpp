#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "cmhanet/tracking/dense_tracker.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

namespace {

Eigen::Matrix4d truth(const RgbdFrame& source, const RgbdFrame& target) {
  return target.pose->inverse() * *source.pose;
}

}  // namespace

TEST(DenseTracker, PyramidHalvesTheCameraThreeTimes) {
  const auto pyramid = buildDepthPyramid(test::shippedFrame(100));
  ASSERT_EQ(pyramid.size(), 3u);
  EXPECT_EQ(pyramid[0].vertices.cols, 320);
  EXPECT_EQ(pyramid[2].vertices.rows, 60);
  EXPECT_NEAR(pyramid[1].K.fx * 4, test::shippedFrame(100).depth_intrinsics.fx, 1e-9);
  // Normals are unit length and face the camera.
  int normals = 0;
  for (int v = 0; v < pyramid[0].normals.rows; ++v)
    for (int u = 0; u < pyramid[0].normals.cols; ++u) {
      const cv::Vec3f n = pyramid[0].normals.at<cv::Vec3f>(v, u);
      if (!std::isfinite(n[0])) continue;
      ++normals;
      ASSERT_NEAR(cv::norm(n), 1.0, 1e-4);
      ASSERT_LE(n.dot(pyramid[0].vertices.at<cv::Vec3f>(v, u)), 0.f);
    }
  EXPECT_GT(normals, 320 * 240 / 2);
}

TEST(DenseTracker, TracksConsecutiveAndFifthFramesFromIdentity) {
  // Real 30 Hz frames; the tracker starts from identity (no motion prior).
  const RgbdFrame a = test::shippedFrame(100);
  const auto target = buildDepthPyramid(a);
  for (int n : {101, 105}) {
    const RgbdFrame b = test::shippedFrame(n);
    const DenseTrackResult r = denseTrack(buildDepthPyramid(b), target, Eigen::Matrix4d::Identity());
    const Eigen::Matrix4d T = truth(b, a);
    EXPECT_TRUE(r.success) << n << ": " << r.message;
    // 0.5 deg with depth alone; the colour term lands 0.66 deg from the ground truth
    // on frame 105 (7-Scenes' colour is not registered to its depth), while it
    // brings the trajectory over whole runs nearer the truth (cmhanet_track).
    EXPECT_LT(rotationErrorDeg(r.T_target_source, T), 0.75) << n;
    EXPECT_LT(translationErrorM(r.T_target_source, T), 0.01) << n;
    EXPECT_GT(r.inlier_fraction, 0.6) << n;
    EXPECT_GT(r.conditioning, 1e-3) << n;
  }
}

TEST(DenseTracker, SaysLostWhenTheViewChangesCompletely) {
  // Frame 100 against frame 100 turned 90 degrees away: nothing overlaps.
  const auto pyramid = buildDepthPyramid(test::shippedFrame(100));
  const DenseTrackResult r = denseTrack(pyramid, pyramid, test::makeTransform(90.0, {0, 1, 0}, {0, 0, 0}));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("lost"), std::string::npos) << r.message;
}

TEST(DenseTracker, RefusesBadInput) {
  RgbdFrame empty = test::shippedFrame(100);
  empty.depth = cv::Mat();
  EXPECT_THROW(buildDepthPyramid(empty), InputError);
  const auto pyramid = buildDepthPyramid(test::shippedFrame(100));
  EXPECT_THROW(denseTrack(pyramid, {}, Eigen::Matrix4d::Identity()), InputError);
}

TEST(DenseTracker, FollowsTwoSecondsOfFramesAgainstKeyframes) {
  // Frames 100-159, each tracked against the current keyframe (a new one every
  // 10 frames) from a constant-velocity prediction, as the live tracker does. The
  // end pose stays close to the ground truth (itself KinectFusion's estimate).
  const RgbdFrame first = test::shippedFrame(100);
  auto keyframe = buildDepthPyramid(first);
  Eigen::Matrix4d T_first_keyframe = Eigen::Matrix4d::Identity(), T_keyframe_previous = Eigen::Matrix4d::Identity(),
                  velocity = Eigen::Matrix4d::Identity();  // previous <- current
  RgbdFrame last;
  for (int n = 101; n < 160; ++n) {
    last = test::shippedFrame(n);
    const auto current = buildDepthPyramid(last);
    const DenseTrackResult r = denseTrack(current, keyframe, T_keyframe_previous * velocity);
    ASSERT_TRUE(r.success) << n << ": " << r.message;
    velocity = T_keyframe_previous.inverse() * r.T_target_source;
    T_keyframe_previous = r.T_target_source;
    if ((n - 100) % 10 == 0) {
      T_first_keyframe = T_first_keyframe * r.T_target_source;
      T_keyframe_previous.setIdentity();
      keyframe = current;
    }
  }
  const Eigen::Matrix4d estimate = T_first_keyframe * T_keyframe_previous, T = truth(last, first);
  std::cout << "dense tracker, frames 100-159: " << rotationErrorDeg(estimate, T) << " deg, "
            << translationErrorM(estimate, T) << " m from the ground truth\n";
  EXPECT_LT(rotationErrorDeg(estimate, T), 3.0);
  EXPECT_LT(translationErrorM(estimate, T), 0.06);
}

// The colour term's input: grey levels on each level's depth grid, straight from
// registered colour, or through the extrinsic for a depth camera of its own (here
// half the resolution at the colour camera's centre, so both must agree); none
// without colour or with the term off.
TEST(DenseTracker, IntensityOnTheDepthGridRegisteredOrThroughTheExtrinsic) {
  const RgbdFrame registered = test::shippedFrame(100);
  DenseTrackerOptions two_levels;  // grey levels on the two finest, to compare with the half-size camera's finest
  two_levels.photometric_levels = 2;
  const auto full = buildDepthPyramid(registered, two_levels);
  EXPECT_TRUE(full[2].intensity.empty());  // none where the colour term does not run
  ASSERT_EQ(full[0].intensity.size(), full[0].vertices.size());
  EXPECT_EQ(full[0].gradient_x.size(), full[0].vertices.size());
  RgbdFrame unregistered = registered;
  cv::resize(registered.depth, unregistered.depth, cv::Size(320, 240), 0, 0, cv::INTER_NEAREST);
  unregistered.depth_registered_to_color = false;
  unregistered.color_intrinsics = registered.depth_intrinsics;
  unregistered.depth_intrinsics.fx /= 2, unregistered.depth_intrinsics.fy /= 2;
  unregistered.depth_intrinsics.cx /= 2, unregistered.depth_intrinsics.cy /= 2;
  unregistered.depth_intrinsics.width = 320, unregistered.depth_intrinsics.height = 240;
  const auto half = buildDepthPyramid(unregistered);
  ASSERT_EQ(half[0].intensity.size(), full[1].intensity.size());
  double sum = 0.0;
  int n = 0;
  for (int v = 0; v < half[0].intensity.rows; ++v)
    for (int u = 0; u < half[0].intensity.cols; ++u) {
      const float a = half[0].intensity.at<float>(v, u), b = full[1].intensity.at<float>(v, u);
      if (std::isfinite(a) && std::isfinite(b)) sum += std::abs(a - b), ++n;
    }
  ASSERT_GT(n, 160 * 120 / 2);
  EXPECT_LT(sum / n, 0.03);  // the same image, sampled a little differently
  DenseTrackerOptions depth_alone;
  depth_alone.photometric_weight = 0.0;
  EXPECT_TRUE(buildDepthPyramid(registered, depth_alone)[0].intensity.empty());
  RgbdFrame no_colour = registered;
  no_colour.color.release();
  EXPECT_TRUE(buildDepthPyramid(no_colour)[0].intensity.empty());
}
