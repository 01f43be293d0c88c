#include <gtest/gtest.h>

#include <random>

#include "cmhanet/errors.hpp"
#include "cmhanet/metrics.hpp"
#include "cmhanet/registration.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

TEST(Registrar, ClassicalRegistersRealFramesTightly) {
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(120);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  const Registrar registrar;
  const RegistrationResult r = registrar.align(a, b);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.front_end, "classical");
  EXPECT_LT(rotationErrorDeg(r.T_target_source, truth), 2.0);
  EXPECT_LT(translationErrorM(r.T_target_source, truth), 0.05);
  EXPECT_GT(r.inlier_ratio, 0.1);
  EXPECT_GT(r.overlap, 0.5);
  EXPECT_GT(inlierRatio(r.correspondences, truth), 0.1);
  EXPECT_GE(r.timings.size(), 4u);
}

TEST(Registrar, ReportsFailureOnUnrelatedClouds) {
  const Registrar registrar;
  const PreparedFrame frame = registrar.prepare(test::shippedFrame(100));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> box(-1.f, 1.f);
  PointCloud noise;
  noise.points.resize(5000, 3);
  for (Eigen::Index i = 0; i < noise.points.rows(); ++i) noise.points.row(i) << box(rng), box(rng), 2.f + box(rng);
  const RegistrationResult r = registrar.align(frame, registrar.prepare(noise));
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.message.empty());
}

TEST(Registrar, BadInputRaisesInputError) {
  const Registrar registrar;
  EXPECT_THROW(registrar.prepare(RgbdFrame{}), InputError);
  PointCloud nan_cloud;
  nan_cloud.points = Points::Constant(10, 3, std::nanf(""));
  EXPECT_THROW(registrar.prepare(nan_cloud), InputError);
  RegistrationOptions options;
  options.method = "cmhanet";
  EXPECT_THROW(Registrar{options}, InputError);  // no model can be loaded by this build yet
  EXPECT_THROW(estimatorFromString("icp"), InputError);
}

TEST(Registrar, RefineJudgesAGivenTransformWithTheSameTest) {
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(120);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  const Registrar registrar;
  const PreparedFrame s = registrar.prepare(a), t = registrar.prepare(b);
  // From 2 deg / 2 cm off, ICP comes back to the truth and the test accepts it.
  const RegistrationResult near = registrar.refine(s, t, test::makeTransform(2, {0, 1, 0}, {0.02, 0, 0}) * truth);
  EXPECT_TRUE(near.success) << near.message;
  EXPECT_LT(rotationErrorDeg(near.T_target_source, truth), 2.0);
  EXPECT_GT(near.structure_overlap, 0.3);
  EXPECT_LT(near.free_space, 0.02);
  // Half a metre away and turned, it does not; the message names every figure.
  const RegistrationResult far = registrar.refine(s, t, test::makeTransform(40, {0, 1, 0}, {0.5, 0, 0}) * truth);
  EXPECT_FALSE(far.success);
  EXPECT_NE(far.message.find("structure overlap"), std::string::npos) << far.message;
  EXPECT_NE(far.message.find("free-space violation"), std::string::npos) << far.message;
}
