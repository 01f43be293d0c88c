#include <gtest/gtest.h>

#include "cmhanet/features/colour_agreement.hpp"
#include "cmhanet/geometry/kdtree.hpp"
#include "cmhanet/geometry/planes.hpp"
#include "cmhanet/geometry/visibility.hpp"
#include "cmhanet/refinement/pose_probes.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

TEST(Metrics, RotationAndTranslationErrors) {
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  EXPECT_NEAR(rotationErrorDeg(test::makeTransform(10, {0, 0, 1}, {0, 0, 0}), I), 10.0, 1e-9);
  EXPECT_NEAR(rotationErrorDeg(test::makeTransform(180, {1, 0, 0}, {0, 0, 0}), I), 180.0, 1e-6);
  EXPECT_NEAR(translationErrorM(test::makeTransform(0, {0, 0, 1}, {0.3, 0.4, 0}), I), 0.5, 1e-12);
}

TEST(Metrics, RecallThresholds) {
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  EXPECT_TRUE(isRegistered(test::makeTransform(14.9, {0, 1, 0}, {0.29, 0, 0}), I));
  EXPECT_FALSE(isRegistered(test::makeTransform(15.1, {0, 1, 0}, {0, 0, 0}), I));
  EXPECT_FALSE(isRegistered(test::makeTransform(0, {0, 1, 0}, {0.31, 0, 0}), I));
  EXPECT_TRUE(isTightlyRegistered(test::makeTransform(1.9, {0, 1, 0}, {0.0, 0.049, 0}), I));
  EXPECT_FALSE(isTightlyRegistered(test::makeTransform(2.1, {0, 1, 0}, {0, 0, 0}), I));
  EXPECT_FALSE(isTightlyRegistered(test::makeTransform(0, {0, 1, 0}, {0.051, 0, 0}), I));
}

TEST(Metrics, PosesApartByEitherAngleOrDistance) {
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  EXPECT_FALSE(posesApart(test::makeTransform(4.9, {0, 0, 1}, {0.09, 0, 0}), I, 5.0, 0.1));
  EXPECT_TRUE(posesApart(test::makeTransform(5.1, {0, 0, 1}, {0, 0, 0}), I, 5.0, 0.1));
  EXPECT_TRUE(posesApart(test::makeTransform(0, {0, 0, 1}, {0, 0.11, 0}), I, 5.0, 0.1));
}

TEST(PoseProbes, TwelveStartsEachTheAskedStepFromThePoseTurnedAboutTheCentre) {
  const Eigen::Matrix4d T = test::makeTransform(30, {1, 2, 3}, {0.5, -0.2, 1.0});
  const Eigen::Vector3d centre(0.3, 0.1, 2.0);
  const std::vector<Eigen::Matrix4d> starts = probeStarts(T, centre, 20.0, 0.2);
  ASSERT_EQ(starts.size(), 12u);
  for (size_t k = 0; k < 6; ++k) {  // turns: 20 degrees each, the centre stays where it is
    EXPECT_NEAR(rotationErrorDeg(starts[k], T), 20.0, 1e-9) << k;
    const Eigen::Vector3d source_centre = T.inverse().topLeftCorner<3, 4>() * centre.homogeneous();
    EXPECT_LT((starts[k].topLeftCorner<3, 4>() * source_centre.homogeneous() - centre).norm(), 1e-9) << k;
  }
  for (size_t k = 6; k < 12; ++k) {  // moves: 20 cm, no turn
    EXPECT_NEAR(rotationErrorDeg(starts[k], T), 0.0, 1e-6) << k;
    EXPECT_NEAR(translationErrorM(starts[k], T), 0.2, 1e-12) << k;
  }
  // Both ways about every axis: no two starts alike.
  for (size_t a = 0; a < starts.size(); ++a)
    for (size_t b = a + 1; b < starts.size(); ++b) EXPECT_TRUE(posesApart(starts[a], starts[b], 1.0, 0.01));
  EXPECT_EQ(probeStarts(T, centre, 0.0, 0.2).size(), 6u);
  EXPECT_TRUE(probeStarts(T, centre, 0.0, 0.0).empty());
}

TEST(Metrics, RmseInlierRatioAndRecall) {
  Points p(2, 3);
  p << 0, 0, 0, 1, 0, 0;
  // Estimate off by a pure 3 cm x-shift: every point is 3 cm off -> RMSE 0.03.
  EXPECT_NEAR(correspondenceRmse(p, test::makeTransform(0, {0, 0, 1}, {0.03, 0, 0}), Eigen::Matrix4d::Identity()), 0.03,
              1e-7);
  // 90 deg about z: (0,0,0) stays, (1,0,0) -> (0,1,0), off by sqrt 2: RMSE = sqrt(2/2) = 1.
  EXPECT_NEAR(correspondenceRmse(p, test::makeTransform(90, {0, 0, 1}, {0, 0, 0}), Eigen::Matrix4d::Identity()), 1.0,
              1e-6);

  Correspondences c(4);
  c[0].target = {0.05f, 0, 0};  // inside 10 cm
  c[1].target = {0.0f, 0.099f, 0};
  c[2].target = {0.2f, 0, 0};  // outside
  c[3].target = {0, 0, 1};
  EXPECT_DOUBLE_EQ(inlierRatio(c, Eigen::Matrix4d::Identity()), 0.5);
  EXPECT_DOUBLE_EQ(featureMatchRecall({0.5, 0.04, 0.06, 0.01}), 0.5);
}

TEST(Metrics, OverlapOfRealFrames) {
  const Points a = test::shippedPoints(100, 0.05f);
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  EXPECT_DOUBLE_EQ(overlapRatio(a, a, I), 1.0);
  EXPECT_DOUBLE_EQ(overlapRatio(a, a, test::makeTransform(0, {0, 0, 1}, {20, 0, 0})), 0.0);
  // Keep the left half of the target only: overlap drops to about the share of left points.
  Points left(a.rows(), 3);
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    if (a(i, 0) < 0) left.row(n++) = a.row(i);
  left.conservativeResize(n, 3);
  EXPECT_NEAR(overlapRatio(a, left, I), static_cast<double>(n) / a.rows(), 0.03);
}

TEST(KdTree, NearestWithinIsNearestWhereItReachesAndNothingBeyond) {
  // Real points (frame 100 on a 2.5 cm grid) and queries from frame 140 moved
  // 30 cm: some have a neighbour within reach, some not.
  const Points cloud = test::shippedPoints(100, 0.025f);
  const Points queries =
      transformPoints(test::shippedPoints(140, 0.05f), test::makeTransform(10, {0, 1, 0}, {0.3, 0, 0}));
  const PointKdTree tree(cloud);
  for (const float reach : {0.02f, 0.05f, 0.2f}) {
    const float max_sq = reach * reach;
    long within = 0, beyond = 0;
    for (Eigen::Index q = 0; q < queries.rows(); ++q) {
      float d2 = 0.f, bounded_d2 = 0.f;
      const int j = tree.nearest(queries.row(q).data(), d2);
      const int k = tree.nearestWithin(queries.row(q).data(), max_sq, bounded_d2);
      if (d2 <= max_sq) {
        ++within;
        ASSERT_EQ(k, j) << "query " << q << " reach " << reach;
        ASSERT_EQ(bounded_d2, d2);
        // The bound is inclusive: a neighbour exactly at it is found.
        float at_d2 = 0.f;
        ASSERT_EQ(tree.nearestWithin(queries.row(q).data(), d2, at_d2), j);
      } else {
        ++beyond;
        ASSERT_EQ(k, -1) << "query " << q << " reach " << reach;
      }
    }
    EXPECT_GT(within, 20) << reach;
    if (reach < 0.1f) EXPECT_GT(beyond, 20) << reach;
  }
}

TEST(FreeSpace, RightTransformSitsOnTheSurfaceAndAShiftedOneInFrontOfIt) {
  // Real frames 100 -> 110 with their ground-truth pose: the source lies on what
  // the target saw. Pushed 0.4 m towards the target camera, much of it floats in
  // the target's free space.
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(110);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  const Points source = test::shippedPoints(100, 0.025f), target = test::shippedPoints(110, 0.025f);
  EXPECT_LT(freeSpaceViolation(source, target, truth), 0.01);
  Eigen::Matrix4d nearer = truth;
  nearer(2, 3) -= 0.4;
  EXPECT_GT(freeSpaceViolation(source, target, nearer), 0.3);
  EXPECT_EQ(freeSpaceViolation(Points(0, 3), target, truth), 0.0);  // nothing to judge
}

TEST(ColourAgreement, TheTruthLaysColoursOnTheirOwnAndASlideDoesNot) {
  // Real frames 100 -> 110 (2.5 cm grid, colours averaged per voxel): under the
  // ground truth the paired points' grey levels agree; slid 8 cm sideways, as a
  // plane-rich scene lets ICP do, the geometry still pairs most points, but the
  // colours they meet are another surface's.
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(110);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  const PointCloud source = voxelDownsample(depthToPoints(a), 0.025f);
  const PointCloud target = voxelDownsample(depthToPoints(b), 0.025f);
  ASSERT_TRUE(source.hasColors() && target.hasColors());
  const PointKdTree tree(target.points);
  const ColourAgreement right = colourAgreement(source, target, tree, truth, 0.02);
  const ColourAgreement slid =
      colourAgreement(source, target, tree, test::makeTransform(0, {0, 0, 1}, {0.08, 0, 0}) * truth, 0.02);
  ASSERT_TRUE(right.judged && slid.judged);
  EXPECT_GT(right.correlation, 0.8);
  EXPECT_LT(slid.correlation, right.correlation - 0.2);
  EXPECT_GT(slid.pairs, right.pairs / 5);  // still paired: the slide shows in the colours
  // Nothing to judge without colours (a depth-only camera) or without contrast.
  PointCloud grey_source = source;
  grey_source.colors.setConstant(0.5f);
  EXPECT_FALSE(colourAgreement(grey_source, target, tree, truth, 0.02).judged);
  PointCloud no_colours = source;
  no_colours.colors.resize(0, 3);
  EXPECT_FALSE(colourAgreement(no_colours, target, tree, truth, 0.02).judged);
}

TEST(Planes, DominantPlaneOfAFloorWithABoxOnIt) {
  // A 2 x 2 m floor (z = 0) sampled every 5 cm and a 40 cm box standing on it.
  std::vector<Eigen::Vector3f> rows;
  for (int x = -20; x <= 20; ++x)
    for (int y = -20; y <= 20; ++y) rows.emplace_back(0.05f * x, 0.05f * y, 0.f);
  for (int a = 0; a <= 8; ++a)
    for (int h = 1; h <= 8; ++h) {
      rows.emplace_back(0.05f * a, 0.f, 0.05f * h);  // front face
      rows.emplace_back(0.f, 0.05f * a, 0.05f * h);  // side face
    }
  Points points(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t i = 0; i < rows.size(); ++i) points.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  const auto plane = dominantPlane(points);
  ASSERT_TRUE(plane);
  EXPECT_GT(std::abs(plane->normal.z()), 0.999);
  EXPECT_EQ(plane->inliers.size(), 41u * 41u);
  const Points off = offDominantPlane(points);
  EXPECT_EQ(off.rows(), static_cast<Eigen::Index>(rows.size()) - 41 * 41);
  EXPECT_GT(off.col(2).minCoeff(), 0.02f);  // what is left stands off the floor
  EXPECT_FALSE(dominantPlane(Points(2, 3)));
  EXPECT_EQ(offDominantPlane(Points(2, 3)).rows(), 2);
}
