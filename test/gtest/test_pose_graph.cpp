#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/loop_closure.hpp"
#include "cmhanet/odometry/pose_graph.hpp"
#include "cmhanet/odometry/sequential_global.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "odometry_session.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;
using namespace cmhanet::odometry;

namespace {

Eigen::Matrix4d pose(double x, double y, double z, double yaw_rad) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.topRightCorner<3, 1>() << x, y, z;
  return T;
}

/// A camera going once round a circle of 1 m (40 keyframes, the last near the first).
struct Circle {
  static constexpr int kKeyframes = 40;
  std::vector<Eigen::Matrix4d> truth;
  Circle() {
    for (int k = 0; k < kKeyframes; ++k) {
      const double a = 2.0 * M_PI * k / (kKeyframes + 1);
      truth.push_back(pose(std::cos(a), std::sin(a), 0.0, a + M_PI / 2));
    }
  }
  Eigen::Matrix4d step(int from, int to) const { return truth[from].inverse() * truth[to]; }
  /// A graph of the odometry: each step turns 0.4 deg too far and is 3 % too long (drift).
  PoseGraph odometry() const {
    PoseGraph graph;
    graph.addKeyframe(0, truth[0]);
    for (int k = 1; k < kKeyframes; ++k) {
      Eigen::Matrix4d measured = step(k - 1, k);
      measured.topRightCorner<3, 1>() *= 1.03;
      measured = measured * pose(0, 0, 0, 0.4 * M_PI / 180.0);
      graph.addKeyframe(k, *graph.pose(k - 1) * measured);
      graph.addStep(k - 1, k, measured, stepNoise(measured, StepNoiseModel{}));
    }
    return graph;
  }
  double worstError(const PoseGraph& graph) const {
    double worst = 0.0;
    for (int k = 0; k < kKeyframes; ++k) worst = std::max(worst, translationErrorM(*graph.pose(k), truth[k]));
    return worst;
  }
};

Covariance6 closureCovariance() {
  Covariance6 cov = Covariance6::Zero();
  cov.diagonal() << 4e-4, 4e-4, 4e-4, 1e-3, 1e-3, 1e-3;
  return cov;
}

}  // namespace

TEST(PoseGraph, ALoopClosureTakesOutTheDrift) {
  const Circle circle;
  PoseGraph graph = circle.odometry();
  const double drifted = circle.worstError(graph);
  ASSERT_GT(drifted, 0.2);  // the odometry alone ends far from where it started
  double chi2 = 0.0;
  ASSERT_TRUE(graph.addLoopClosure(0, Circle::kKeyframes - 1, circle.step(0, Circle::kKeyframes - 1),
                                   closureCovariance(), &chi2))
      << chi2;
  const PoseGraphSolve solve = graph.optimise();
  ASSERT_TRUE(solve.solved);
  EXPECT_EQ(solve.rejected, 0);
  EXPECT_LT(solve.final_cost, solve.initial_cost);
  EXPECT_LT(circle.worstError(graph), drifted / 4) << "before " << drifted;
  // The anchor stays where it was: map = odom at the first keyframe.
  EXPECT_LT(translationErrorM(*graph.pose(0), circle.truth[0]), 1e-9);
}

TEST(PoseGraph, AClosureThatContradictsTheChainIsRefused) {
  const Circle circle;
  PoseGraph graph = circle.odometry();
  // Keyframe 39 claimed 1.5 m and 90 degrees from where keyframe 0 sees it.
  const Eigen::Matrix4d wrong = circle.step(0, Circle::kKeyframes - 1) * pose(1.5, 0.0, 0.0, M_PI / 2);
  double chi2 = 0.0;
  EXPECT_FALSE(graph.addLoopClosure(0, Circle::kKeyframes - 1, wrong, closureCovariance(), &chi2));
  EXPECT_GT(chi2, 22.46);
  EXPECT_EQ(graph.loopClosures(), 0u);
  EXPECT_FALSE(graph.addLoopClosure(0, 99, wrong, closureCovariance())) << "an unknown keyframe";
}

TEST(PoseGraph, AWrongClosureTheOtherClosuresOutvoteIsDropped) {
  const Circle circle;
  const int last = Circle::kKeyframes - 1;
  // Right closures from the last three keyframes back to the first three.
  PoseGraph right = circle.odometry();
  for (int k = 0; k < 3; ++k)
    ASSERT_TRUE(right.addLoopClosure(k, last - k, circle.step(k, last - k), closureCovariance()));
  PoseGraph graph = right;
  ASSERT_TRUE(right.optimise().solved);
  // A wrong one (0.25 m off) between keyframes 2 and 36 that the loose chain
  // between them still allows; the right closures around it do not.
  const Eigen::Matrix4d wrong = circle.step(2, last - 3) * pose(0.0, 0.25, 0.0, 0.0);
  ASSERT_TRUE(graph.addLoopClosure(2, last - 3, wrong, closureCovariance()));
  const PoseGraphSolve solve = graph.optimise();
  ASSERT_TRUE(solve.solved);
  EXPECT_EQ(solve.rejected, 1);
  EXPECT_EQ(graph.loopClosures(), 3u);
  for (const PoseGraphEdge& e : graph.edges())
    if (e.loop) EXPECT_NE(e.to, last - 3) << "the wrong closure is still in the graph";
  // What the right closures alone give.
  for (int k = 0; k < Circle::kKeyframes; ++k) EXPECT_LT(translationErrorM(*graph.pose(k), *right.pose(k)), 1e-3) << k;
}

// ---- loop closing on real frames ---------------------------------------------

TEST(LoopClosure, ARoundTripOverTheShippedFramesClosesRightLoops) {
  // There and back: the even frames out, the odd ones back (make_bag.py --round-trip),
  // so the camera returns on frames it has not seen. The classical front end: the
  // network's closures run in the rostest.
  std::vector<int> numbers;
  for (int n = 100; n <= 178; n += 2) numbers.push_back(n);
  for (int n = 179; n >= 101; n -= 2) numbers.push_back(n);
  const Registrar registrar;
  test::OdometrySession session(registrar, 100);
  session.run(numbers);
  const LoopClosure& loops = session.loops;
  const std::map<int, Eigen::Matrix4d>& truth = session.truth;
  const LoopClosureStats stats = loops.stats();
  EXPECT_EQ(stats.keyframes, static_cast<int>(truth.size()));
  ASSERT_GE(stats.accepted, 1) << stats.candidates << " candidates, " << stats.verified << " verified";
  for (const LoopClosureEdge& closure : loops.closures())
    EXPECT_TRUE(isRegistered(closure.T_from_to, truth.at(closure.from).inverse() * truth.at(closure.to)))
        << "closure " << closure.from << " -> " << closure.to << " is wrong by the ground truth";
  // The map's keyframes carry their frames' stamps; map <- odom is what the newest says.
  const auto map = loops.mapPoses();
  ASSERT_EQ(map.size(), truth.size());
  const int newest = map.rbegin()->first;
  EXPECT_LT(translationErrorM(loops.mapFromOdom() * *session.store.get(newest)->T_odom_keyframe,
                              map.rbegin()->second.T_map_keyframe),
            1e-9);
}

TEST(PoseGraph, ALoadedMapHoldsStillAndGatesTheClosuresOfTheSessionInIt) {
  // The circle's keyframes as a loaded map (fixed, ids -2 ...); a session's
  // drifting chain placed in it at the map's first keyframe, going round again.
  const Circle circle;
  const auto mapId = [](int k) { return -2 - k; };
  PoseGraph graph;
  for (int k = 0; k < Circle::kKeyframes; ++k) graph.addKeyframe(mapId(k), circle.truth[k], true);
  graph.addKeyframe(0, circle.truth[0]);
  graph.addStep(mapId(0), 0, Eigen::Matrix4d::Identity(), closureCovariance());
  const int last = Circle::kKeyframes - 1;
  for (int k = 1; k <= last; ++k) {
    Eigen::Matrix4d measured = circle.step(k - 1, k);
    measured.topRightCorner<3, 1>() *= 1.03;
    measured = measured * pose(0, 0, 0, 0.4 * M_PI / 180.0);
    graph.addKeyframe(k, *graph.pose(k - 1) * measured);
    graph.addStep(k - 1, k, measured, stepNoise(measured, StepNoiseModel{}));
  }
  const double drifted = translationErrorM(*graph.pose(last), circle.truth[last]);
  ASSERT_GT(drifted, 0.2);
  // A closure to another of the map's keyframes than the one the session started
  // at: the chain between them runs through two fixed keyframes.
  const Eigen::Matrix4d wrong = circle.step(last, last) * pose(1.5, 0.0, 0.0, M_PI / 2);
  EXPECT_FALSE(graph.addLoopClosure(mapId(last), last, wrong, closureCovariance()));
  ASSERT_TRUE(graph.addLoopClosure(mapId(last), last, Eigen::Matrix4d::Identity(), closureCovariance()));
  ASSERT_TRUE(graph.optimise().solved);
  EXPECT_LT(translationErrorM(*graph.pose(last), circle.truth[last]), 0.05) << "before " << drifted;
  for (int k = 0; k < Circle::kKeyframes; ++k)
    EXPECT_LT(translationErrorM(*graph.pose(mapId(k)), circle.truth[k]), 1e-12) << "the map moved at " << k;
}
