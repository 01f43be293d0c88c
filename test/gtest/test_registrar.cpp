#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/planes.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "cmhanet/registration/registration.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

namespace {

// How many times a result's timings list `stage` (a stage that ran).
long stageCount(const RegistrationResult& r, const std::string& stage) {
  return std::count_if(r.timings.begin(), r.timings.end(), [&](const StageTiming& t) { return t.stage == stage; });
}

// The shipped network with LGR (the node's front end): what the network tests vary.
RegistrationOptions networkLgrOptions() {
  RegistrationOptions options;
  options.method = "cmhanet";
  options.model_path = CMHANET_SOURCE_MODEL;
  options.estimator = Estimator::Lgr;
  return options;
}

// A registrar made from `options`, aligning two frames it prepares itself.
RegistrationResult alignWith(const RegistrationOptions& options, const RgbdFrame& source, const RgbdFrame& target) {
  const Registrar registrar(options);
  return registrar.align(registrar.prepare(source), registrar.prepare(target));
}

}  // namespace

TEST(Registrar, ClassicalRegistersRealFramesTightly) {
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(120);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  const Registrar registrar;
  const RegistrationResult r = registrar.align(a, b);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.front_end, FrontEnd::Classical);
  EXPECT_LT(rotationErrorDeg(r.T_target_source, truth), 2.0);
  EXPECT_LT(translationErrorM(r.T_target_source, truth), 0.05);
  EXPECT_GT(r.inlier_ratio, 0.1);
  EXPECT_GT(r.overlap, 0.5);
  EXPECT_GT(inlierRatio(r.correspondences, truth), 0.1);
  EXPECT_GE(r.timings.size(), 4u);
  // The uniqueness check ran (a kitchen corner pins the pose down) and found no rival.
  EXPECT_EQ(r.rival_fitness_ratio, 0.0);
  EXPECT_TRUE(
      std::any_of(r.timings.begin(), r.timings.end(), [](const StageTiming& t) { return t.stage == "uniqueness"; }));
}

TEST(Registrar, ARepeatedStructureIsAmbiguous) {
  // A real floor (frame 100's dominant plane) against the same floor beside a
  // copy of itself 25 cm along the plane: two poses fit it, exactly alike.
  // Every other term of the success test passes either (the structure test,
  // which alone would reject a bare floor, is off here); ICP started 20 cm
  // along settles on the copy, and the uniqueness check says it is ambiguous.
  const Points points = test::shippedPoints(100, 0.01f);
  const std::optional<Plane> plane = dominantPlane(points);
  ASSERT_TRUE(plane);
  ASSERT_GT(plane->inliers.size(), 2000u);
  const Eigen::Index n = static_cast<Eigen::Index>(plane->inliers.size());
  const Eigen::Vector3d along = (Eigen::Vector3d::UnitX() - plane->normal.x() * plane->normal).normalized();
  const Eigen::RowVector3f step = (0.25 * along).transpose().cast<float>();
  PointCloud floor, twice;
  floor.points.resize(n, 3);
  twice.points.resize(2 * n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    floor.points.row(k) = points.row(plane->inliers[static_cast<size_t>(k)]);
    twice.points.row(k) = floor.points.row(k);
    twice.points.row(n + k) = floor.points.row(k) + step;
  }
  RegistrationOptions options;
  options.min_structure_overlap = 0.0;
  const Eigen::Matrix4d identity = Eigen::Matrix4d::Identity();
  const auto registerFloor = [&](const RegistrationOptions& o) {
    const Registrar registrar(o);
    return registrar.align(registrar.prepare(floor), registrar.prepare(twice), &identity);
  };
  const RegistrationResult ambiguous = registerFloor(options);
  EXPECT_FALSE(ambiguous.success) << ambiguous.message;
  EXPECT_EQ(ambiguous.rejection, Rejection::Ambiguous) << ambiguous.message;
  EXPECT_EQ(ambiguous.failed_terms, 0u) << "it passed every term; a rival passed too";
  EXPECT_GE(ambiguous.rival_fitness_ratio, options.uniqueness.fitness_ratio);
  options.uniqueness.enabled = false;
  const RegistrationResult unchecked = registerFloor(options);
  EXPECT_TRUE(unchecked.success) << unchecked.message;
  EXPECT_TRUE(std::isnan(unchecked.rival_fitness_ratio));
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

TEST(Registrar, FramesThatShareNoSurfaceAreClaimedByNoFrontEnd) {
  // TUM fr1/rpy frame 60 looks down at a desk, frame 165 across the room: the
  // ground truth lays no point of one within 5 cm of the other. The network
  // still finds a pose that lays 61 % of the desk on the room with 119 inliers,
  // ICP fitness 0.43 and a residual within the limit; the free-space term (it
  // puts points in front of surfaces the camera saw), the colour term and the
  // uniqueness check each reject it. Every claim on such a pair is wrong; the
  // tuning sets' impostor pairs (training frames that share no surface) get none.
  const RgbdFrame desk = test::shippedTumFrame(60), room = test::shippedTumFrame(165);
  RegistrationOptions alone = networkLgrOptions();
  alone.classical_fallback = false;
  RegistrationOptions with_fallback = networkLgrOptions();
  for (const RegistrationOptions& options : {RegistrationOptions{}, alone, with_fallback}) {
    const RegistrationResult r = alignWith(options, desk, room);
    EXPECT_FALSE(r.success) << options.method << ": " << r.message;
    EXPECT_FALSE(r.message.empty());
  }
  // Each of the two evidence terms alone is enough ...
  RegistrationOptions no_colour = alone, no_free_space = alone;
  no_colour.min_colour_agreement = -1.0;
  no_free_space.max_free_space = 1.0;
  EXPECT_FALSE(alignWith(no_colour, desk, room).success);
  EXPECT_FALSE(alignWith(no_free_space, desk, room).success);
  // ... and without them and the uniqueness check the network's pose would be
  // claimed, far from the truth: what this test guards is those terms.
  RegistrationOptions unguarded = no_colour;
  unguarded.max_free_space = 1.0;
  unguarded.uniqueness.enabled = false;
  const RegistrationResult wrong = alignWith(unguarded, desk, room);
  EXPECT_TRUE(wrong.success) << wrong.message;
  EXPECT_GT(rotationErrorDeg(wrong.T_target_source, room.pose->inverse() * *desk.pose), 45.0);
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
  RegistrationOptions bad_probe;
  bad_probe.uniqueness.probe_deg = -1.0;
  EXPECT_THROW(Registrar{bad_probe}, InputError);
  RegistrationOptions huge_consensus;
  huge_consensus.consensus.max_matches = -1;  // its bits cost the square: refused, not allocated
  EXPECT_THROW(Registrar{huge_consensus}, InputError);
  RegistrationOptions negative_seeds;
  negative_seeds.consensus.seeds = -3;
  EXPECT_THROW(Registrar{negative_seeds}, InputError);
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
  // Half a metre away and turned, it does not: the result says which terms failed.
  const RegistrationResult far = registrar.refine(s, t, test::makeTransform(40, {0, 1, 0}, {0.5, 0, 0}) * truth);
  EXPECT_FALSE(far.success);
  EXPECT_EQ(far.rejection, Rejection::FailedTest);
  EXPECT_TRUE(far.failed(kStructureOverlap)) << far.message;
  EXPECT_TRUE(far.failed(kOverlap)) << far.message;
  EXPECT_EQ(near.rejection, Rejection::None);
  EXPECT_EQ(near.failed_terms, 0u);
}

TEST(Registrar, ColoursThatDisagreeRejectAFitThatGeometryAccepts) {
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(120);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  RegistrationOptions options;
  const Registrar registrar(options);
  const PreparedFrame s = registrar.prepare(a), t = registrar.prepare(b);
  const RegistrationResult right = registrar.refine(s, t, truth);
  ASSERT_TRUE(right.success) << right.message;
  ASSERT_FALSE(std::isnan(right.colour_agreement));
  EXPECT_GT(right.colour_agreement, options.min_colour_agreement);
  // The same evidence judged by a test that asks the colours for more than they give.
  options.min_colour_agreement = std::min(1.0, right.colour_agreement + 0.01);
  const RegistrationResult strict = Registrar(options).refine(s, t, truth);
  EXPECT_FALSE(strict.success);
  EXPECT_EQ(strict.failed_terms, static_cast<unsigned>(kColourAgreement)) << strict.message;
  // A frame without colours cannot be judged on them: the term lets it pass.
  RgbdFrame grey_a = a, grey_b = b;
  grey_a.color = cv::Mat();
  grey_b.color = cv::Mat();
  const RegistrationResult colourless =
      Registrar(options).refine(registrar.prepare(grey_a), registrar.prepare(grey_b), truth);
  EXPECT_TRUE(colourless.success) << colourless.message;
  EXPECT_TRUE(std::isnan(colourless.colour_agreement));
}

TEST(Registrar, FallbackPreparesEachFrameOnceAndKeepsIt) {
  RegistrationOptions options = networkLgrOptions();
  options.min_overlap = 2.0;  // no result can pass: both front ends reject, the fallback runs every time
  const Registrar registrar(options);
  const PreparedFrame s = registrar.prepare(test::shippedFrame(100)), t = registrar.prepare(test::shippedFrame(120));
  const RegistrationResult first = registrar.align(s, t);
  EXPECT_FALSE(first.success);
  EXPECT_EQ(stageCount(first, "fallback fpfh"), 2);  // source and target, built now
  EXPECT_EQ(stageCount(first, "fallback match"), 1);
  // A keyframe met again (as relocalisation does): its FPFH is kept, not rebuilt.
  const RegistrationResult again = registrar.align(s, t);
  EXPECT_EQ(stageCount(again, "fallback fpfh"), 0);
  EXPECT_EQ(stageCount(again, "fallback match"), 1);
  EXPECT_TRUE(again.T_target_source.isApprox(first.T_target_source, 1e-9));
  EXPECT_EQ(again.front_end, first.front_end);
}

TEST(Registrar, AStoredFrameKeepsATenthAndMatchesTheSame) {
  // encode builds the frame's attention memory once (the model's `memory`), so that
  // no match builds it again; a frame kept for later drops it, and a match against
  // it rebuilds it by the same operations: the same correspondences.
  const Registrar registrar(networkLgrOptions());
  const model::CmhanetModel* network = registrar.network();
  ASSERT_NE(network, nullptr);
  const auto s = std::make_shared<const PreparedFrame>(registrar.prepare(test::shippedFrame(100)));
  const auto t = std::make_shared<const PreparedFrame>(registrar.prepare(test::shippedFrame(120)));
  const auto stored = registrar.forStorage(s);
  ASSERT_NE(stored, s);
  EXPECT_EQ(registrar.forStorage(stored), stored);  // nothing more to drop
  EXPECT_LT(network->encodingBytes(*stored->encoding) * 4, network->encodingBytes(*s->encoding));
  EXPECT_EQ(stored->coarse.size(), s->coarse.size());
  const Correspondences live = network->match(*s->encoding, *t->encoding);
  const Correspondences kept = network->match(*stored->encoding, *registrar.forStorage(t)->encoding);
  ASSERT_FALSE(live.empty());
  ASSERT_EQ(kept.size(), live.size());
  for (size_t k = 0; k < live.size(); ++k) {
    EXPECT_TRUE(kept[k].source.isApprox(live[k].source, 1e-6f)) << k;
    EXPECT_TRUE(kept[k].target.isApprox(live[k].target, 1e-6f)) << k;
    EXPECT_NEAR(kept[k].weight, live[k].weight, 1e-6f) << k;
    EXPECT_EQ(kept[k].group, live[k].group) << k;
  }
  const Registrar classical;  // nothing to drop
  const auto c = std::make_shared<const PreparedFrame>(classical.prepare(test::shippedFrame(100)));
  EXPECT_EQ(classical.forStorage(c), c);
}

TEST(Registrar, TheFallbackJudgesAsTheClassicalFrontEndOnTheSameFrames) {
  // The fallback prepares its classical frames from the network's ICP clouds; they
  // must be the clouds the classical front end makes itself, or FPFH + RANSAC can
  // answer otherwise (gridding them again merges a few points of a frame).
  RegistrationOptions options;
  options.min_overlap = 2.0;  // every result is rejected: the message lists the classical answer's evidence
  const RgbdFrame source = test::shippedFrame(100), target = test::shippedFrame(120);
  const RegistrationResult alone = alignWith(options, source, target);
  RegistrationOptions network = networkLgrOptions();
  network.min_overlap = options.min_overlap;
  const RegistrationResult fallback = alignWith(network, source, target);
  ASSERT_FALSE(alone.success);
  ASSERT_FALSE(fallback.success);
  const std::string said = "; classical " + alone.message;
  ASSERT_GE(fallback.message.size(), said.size()) << fallback.message;
  EXPECT_EQ(fallback.message.substr(fallback.message.size() - said.size()), said);
}

TEST(Registrar, AnAnswerThatAgreesWithTheCallersEstimateIsNotProbedByEitherFrontEnd) {
  // A caller holding its own estimate (the tracker's step) waives the uniqueness
  // check for answers that agree with it; the network and its classical fallback
  // (cross-checking here, so both answer every pair) honour it alike, each on its
  // own answer and its own frames.
  RegistrationOptions options = networkLgrOptions();
  const Registrar registrar(options);
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(120);
  const PreparedFrame s = registrar.prepare(a), t = registrar.prepare(b);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  const UniquenessWaiver agrees{truth, 5.0, 0.1};
  const RegistrationResult confirmed = registrar.align(s, t, nullptr, true, &agrees);
  ASSERT_TRUE(confirmed.success) << confirmed.message;
  EXPECT_LT(rotationErrorDeg(confirmed.T_target_source, truth), 5.0);
  EXPECT_TRUE(std::isnan(confirmed.rival_fitness_ratio));
  EXPECT_EQ(stageCount(confirmed, "uniqueness"), 0);
  EXPECT_EQ(stageCount(confirmed, "fallback uniqueness"), 0);

  Eigen::Matrix4d elsewhere = truth;
  elsewhere(0, 3) += 1.0;  // an estimate the answers would correct: both are probed
  const UniquenessWaiver disagrees{elsewhere, 5.0, 0.1};
  EXPECT_TRUE(disagrees.needsCheck(truth));
  EXPECT_FALSE(agrees.needsCheck(truth));
  const RegistrationResult probed = registrar.align(s, t, nullptr, true, &disagrees);
  ASSERT_TRUE(probed.success) << probed.message;
  EXPECT_EQ(probed.rival_fitness_ratio, 0.0);
  EXPECT_EQ(stageCount(probed, "uniqueness"), 1);
  EXPECT_EQ(stageCount(probed, "fallback uniqueness"), 1);
  EXPECT_TRUE(probed.T_target_source.isApprox(confirmed.T_target_source, 1e-9));
}
