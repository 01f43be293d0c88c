#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "cmhanet/errors.hpp"
#include "cmhanet/icp.hpp"
#include "cmhanet/metrics.hpp"
#include "cmhanet/normals.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

TEST(Icp, ConvergesFromFiveDegreesFiveCentimetres) {
  // Real consecutive frames 130 -> 135 with their ground-truth relative pose.
  const RgbdFrame a = test::shippedFrame(130), b = test::shippedFrame(135);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  const Points source = test::shippedPoints(130, 0.025f);
  PointCloud target;
  target.points = test::shippedPoints(135, 0.025f);
  target.normals = estimateNormals(target.points, 0.05f);

  const Eigen::Matrix4d perturbation = test::makeTransform(5.0, {1, -1, 0.5}, {0.03, -0.03, 0.025});  // 5 cm
  const double shift = perturbation.topRightCorner<3, 1>().norm();
  ASSERT_NEAR(shift, 0.05, 0.002);
  const Eigen::Matrix4d start = perturbation * truth;
  ASSERT_GT(rotationErrorDeg(start, truth), 4.9);

  IcpOptions options;
  options.max_correspondence_distance = 0.15;
  options.max_iterations = 50;
  const IcpResult r = pointToPlaneIcp(source, target, start, options);
  EXPECT_LT(rotationErrorDeg(r.T_target_source, truth), 1.0);
  EXPECT_LT(translationErrorM(r.T_target_source, truth), 0.02);
  EXPECT_GT(r.fitness, 0.8);
  // Covariance: symmetric, positive definite, small for a well-constrained pair.
  EXPECT_TRUE(r.covariance.isApprox(r.covariance.transpose(), 1e-9));
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(r.covariance);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(eig.eigenvalues().maxCoeff(), 1e-3);
}

TEST(Icp, NeedsTargetNormals) {
  PointCloud target;
  target.points = test::shippedPoints(130, 0.1f);
  EXPECT_THROW(pointToPlaneIcp(target.points, target, Eigen::Matrix4d::Identity()), InputError);
}

namespace {

// A 2 m x 2 m plane (z = 2) sampled every 2 cm, optionally with a wall (x = 1) and
// a floor (y = 1) beside it; normals are exact.
PointCloud planes(bool corner) {
  std::vector<Eigen::Vector3f> p, n;
  for (float a = -1.f; a <= 1.f; a += 0.02f) {
    for (float b = -1.f; b <= 1.f; b += 0.02f) {
      p.emplace_back(a, b, 2.f), n.emplace_back(0.f, 0.f, -1.f);
      if (!corner) continue;
      p.emplace_back(1.f, a, 2.f + b), n.emplace_back(-1.f, 0.f, 0.f);
      p.emplace_back(a, 1.f, 2.f + b), n.emplace_back(0.f, -1.f, 0.f);
    }
  }
  PointCloud cloud;
  cloud.points.resize(static_cast<Eigen::Index>(p.size()), 3);
  cloud.normals.resize(static_cast<Eigen::Index>(p.size()), 3);
  for (size_t k = 0; k < p.size(); ++k) {
    cloud.points.row(static_cast<Eigen::Index>(k)) = p[k].transpose();
    cloud.normals.row(static_cast<Eigen::Index>(k)) = n[k].transpose();
  }
  return cloud;
}

}  // namespace

TEST(Icp, ConditioningSeesAPlaneSlideAndACornerHold) {
  const PointCloud plane = planes(false), corner = planes(true);
  const IcpResult on_plane = pointToPlaneIcp(plane.points, plane, Eigen::Matrix4d::Identity());
  const IcpResult in_corner = pointToPlaneIcp(corner.points, corner, Eigen::Matrix4d::Identity());
  EXPECT_LT(on_plane.conditioning, 1e-6);  // sliding in x, y and turning about z cost nothing
  EXPECT_GT(in_corner.conditioning, 0.05);
  // Real frames of a kitchen sit in between, well away from the plane.
  PointCloud kitchen;
  kitchen.points = test::shippedPoints(130, 0.025f);
  kitchen.normals = estimateNormals(kitchen.points, 0.05f);
  const IcpResult real = pointToPlaneIcp(kitchen.points, kitchen, Eigen::Matrix4d::Identity());
  EXPECT_GT(real.conditioning, 1e-3);
  EXPECT_LE(real.conditioning, 1.0);
}

TEST(Icp, MatchesPinWhatAPlaneLetsSlide) {
  // On a plane, point-to-plane ICP cannot see a slide along it: started 4 cm and
  // 3 deg off, it stays off. Right matches (with a quarter of them wrong, far off)
  // as anchors bring the pose back; on a corner, matches 1 cm noisy do not spoil
  // what the geometry pins.
  const PointCloud plane = planes(false), corner = planes(true);
  const Eigen::Matrix4d start = test::makeTransform(3.0, {0, 0, 1}, {0.04, 0.0, 0.0});
  const auto anchorsOf = [](const PointCloud& cloud, float noise) {
    Correspondences matches;
    for (Eigen::Index k = 0; k < cloud.points.rows(); k += 37) {
      Correspondence c;
      c.source = cloud.points.row(k).transpose();
      const bool wrong = matches.size() % 4 == 3;
      const Eigen::Index other = (k + cloud.points.rows() / 2) % cloud.points.rows();
      c.target = wrong ? Eigen::Vector3f(cloud.points.row(other).transpose())
                       : Eigen::Vector3f(c.source + noise * Eigen::Vector3f::Random());
      matches.push_back(c);
    }
    return matches;
  };
  IcpOptions plain;
  plain.max_correspondence_distance = 0.05;
  const IcpResult slid = pointToPlaneIcp(plane.points, plane, start, plain);
  EXPECT_GT(translationErrorM(slid.T_target_source, Eigen::Matrix4d::Identity()), 0.03);

  const Correspondences on_plane = anchorsOf(plane, 0.f);
  IcpOptions anchored = plain;
  anchored.anchors = &on_plane;
  anchored.anchor_weight = 1.0;
  const IcpResult pinned = pointToPlaneIcp(plane.points, plane, start, anchored);
  EXPECT_LT(translationErrorM(pinned.T_target_source, Eigen::Matrix4d::Identity()), 0.003);
  EXPECT_LT(rotationErrorDeg(pinned.T_target_source, Eigen::Matrix4d::Identity()), 0.2);

  const Correspondences noisy = anchorsOf(corner, 0.01f);
  anchored.anchors = &noisy;
  const IcpResult held = pointToPlaneIcp(corner.points, corner, start, anchored);
  EXPECT_LT(translationErrorM(held.T_target_source, Eigen::Matrix4d::Identity()), 0.002);
  EXPECT_LT(rotationErrorDeg(held.T_target_source, Eigen::Matrix4d::Identity()), 0.1);
}

TEST(Icp, AMotionThePairsCannotSeeTakesNoStep) {
  // Started 4 cm along a plane and 1 cm off it, 3 deg about its normal: with the
  // degeneracy ratio the slide and the turn the plane cannot see stay exactly as
  // started, the distance it can see is corrected; on a corner every motion is seen
  // and the ratio changes nothing; nor on real kitchen frames.
  const PointCloud plane = planes(false), corner = planes(true);
  const Eigen::Matrix4d start = test::makeTransform(3.0, {0, 0, 1}, {0.04, 0.0, 0.01});
  IcpOptions options;
  options.max_correspondence_distance = 0.05;
  options.degeneracy_ratio = 0.01;
  const IcpResult held = pointToPlaneIcp(plane.points, plane, start, options);
  const Eigen::Matrix4d moved = held.T_target_source * start.inverse();  // what ICP did
  EXPECT_NEAR(rotationErrorDeg(held.T_target_source, start), 0.0, 1e-6);
  EXPECT_NEAR(moved(0, 3), 0.0, 1e-6);
  EXPECT_NEAR(moved(1, 3), 0.0, 1e-6);
  EXPECT_NEAR(held.T_target_source(2, 3), 0.0, 1e-4);  // on the plane again

  const IcpResult in_corner = pointToPlaneIcp(corner.points, corner, start, options);
  EXPECT_LT(translationErrorM(in_corner.T_target_source, Eigen::Matrix4d::Identity()), 1e-3);
  EXPECT_LT(rotationErrorDeg(in_corner.T_target_source, Eigen::Matrix4d::Identity()), 0.05);

  const RgbdFrame a = test::shippedFrame(130), b = test::shippedFrame(135);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  PointCloud target;
  target.points = test::shippedPoints(135, 0.025f);
  target.normals = estimateNormals(target.points, 0.05f);
  options.max_correspondence_distance = 0.15;
  options.max_iterations = 50;
  const Eigen::Matrix4d off = test::makeTransform(5.0, {1, -1, 0.5}, {0.03, -0.03, 0.025}) * truth;
  const IcpResult real = pointToPlaneIcp(test::shippedPoints(130, 0.025f), target, off, options);
  EXPECT_LT(rotationErrorDeg(real.T_target_source, truth), 1.0);
  EXPECT_LT(translationErrorM(real.T_target_source, truth), 0.02);
}
