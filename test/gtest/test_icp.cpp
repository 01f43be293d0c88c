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
