#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/normals.hpp"
#include "cmhanet/refinement/icp.hpp"
#include "cmhanet/registration/metrics.hpp"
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
