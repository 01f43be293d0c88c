#include <gtest/gtest.h>

#include <random>

#include "cmhanet/metrics.hpp"
#include "cmhanet_ros/keyframe_store.hpp"
#include "cmhanet_ros/tracker.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;
using namespace cmhanet_ros;

namespace {

std::shared_ptr<const PreparedFrame> prepared(const Registrar& registrar, int number) {
  return std::make_shared<const PreparedFrame>(registrar.prepare(test::shippedFrame(number)));
}

std::shared_ptr<const PreparedFrame> noise(const Registrar& registrar) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> box(-1.f, 1.f);
  PointCloud cloud;
  cloud.points.resize(4000, 3);
  for (Eigen::Index i = 0; i < cloud.points.rows(); ++i) cloud.points.row(i) << box(rng), box(rng), 2.f + box(rng);
  return std::make_shared<const PreparedFrame>(registrar.prepare(cloud));
}

}  // namespace

TEST(Tracker, FollowsShippedFramesAndTakesKeyframes) {
  const Registrar registrar;
  KeyframeStore store;
  TrackerOptions options;
  options.keyframe_delta_trans = 0.05;
  Tracker tracker(registrar, options, store);
  const Eigen::Matrix4d first_pose = *test::shippedFrame(100).pose;

  int keyframes = 0;
  for (int number = 100; number <= 160; number += 10) {
    const TrackingUpdate u = tracker.track(prepared(registrar, number), number / 30.0, "camera");
    ASSERT_TRUE(u.success) << number << ": " << u.registration.message;
    EXPECT_EQ(u.state, TrackingState::Tracking);
    keyframes += u.new_keyframe;
    // Odom = the first camera. On these frames ICP settles 1-3 cm / 1-2.5 deg from the
    // KinectFusion ground truth at 10-40 frame gaps (Open3D's ICP to the same place:
    // bench/peers.py on test/data/pairs.txt), so a chain of keyframes drifts by a few cm.
    const Eigen::Matrix4d truth = first_pose.inverse() * *test::shippedFrame(number).pose;
    EXPECT_LT(translationErrorM(u.T_odom_frame, truth), 0.08) << number;
    EXPECT_LT(rotationErrorDeg(u.T_odom_frame, truth), 4.0) << number;
  }
  EXPECT_GE(keyframes, 2);  // the first frame plus at least one taken by the policy
  EXPECT_EQ(static_cast<int>(store.size()), keyframes);
}

TEST(Tracker, LostOnGarbageThenRecoversAgainstRecentKeyframes) {
  const Registrar registrar;
  KeyframeStore store;
  Tracker tracker(registrar, TrackerOptions{}, store);
  ASSERT_TRUE(tracker.track(prepared(registrar, 100), 0.0, "camera").success);
  const TrackingUpdate lost = tracker.track(noise(registrar), 0.1, "camera");
  EXPECT_FALSE(lost.success);
  EXPECT_EQ(lost.state, TrackingState::Lost);
  EXPECT_FALSE(lost.registration.message.empty());
  EXPECT_EQ(store.size(), 1u);  // a failed frame never becomes a keyframe
  const TrackingUpdate back = tracker.track(prepared(registrar, 105), 0.2, "camera");
  EXPECT_TRUE(back.success) << back.registration.message;
  EXPECT_EQ(back.state, TrackingState::Tracking);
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
  EXPECT_TRUE(store.recentWithPose(5).empty());  // none of them has a pose
  store.clear();
  EXPECT_EQ(store.size(), 0u);
  EXPECT_FALSE(store.get(b));
}
