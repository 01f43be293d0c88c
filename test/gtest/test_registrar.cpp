#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "cmhanet/errors.hpp"
#include "cmhanet/metrics.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/planes.hpp"
#include "cmhanet/registration.hpp"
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
  EXPECT_EQ(r.front_end, "classical");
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
  EXPECT_NE(ambiguous.message.find("ambiguous"), std::string::npos) << ambiguous.message;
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

TEST(Registrar, RotatedLooksEncodeTheSourceAgainWhenTheFirstLookIsRejected) {
  // TUM fr1/rpy frames 3 and 67 (ground-truth overlap 0.26): the network's first
  // pose is right within 3.1 deg but its free-space violation (0.049) fails the
  // test. The look with the source turned 45 deg about its camera's y axis is
  // encoded, matched and judged on its own, and passes, 2.2 deg from the truth:
  // the matches' source ends were turned back, or no pose near it could pass.
  // It becomes the estimate, unclaimed.
  const RgbdFrame source = test::shippedTumFrame(3), target = test::shippedTumFrame(67);
  const Eigen::Matrix4d truth = target.pose->inverse() * *source.pose;
  RegistrationOptions first_look_only = networkLgrOptions();
  first_look_only.classical_fallback = false;
  first_look_only.rotated_looks_deg = 0.0;
  const Registrar plain(first_look_only);
  EXPECT_FALSE(plain.prepare(source).colour_view) << "a frame keeps its colour view only for the looks";
  const RegistrationResult rejected = alignWith(first_look_only, source, target);
  EXPECT_FALSE(rejected.success) << rejected.message;
  EXPECT_EQ(stageCount(rejected, "rotated looks"), 0);

  RegistrationOptions with_looks = first_look_only;
  with_looks.rotated_looks_deg = 45.0;
  const RegistrationResult looked = alignWith(with_looks, source, target);
  // The look's pose is the estimate now, but a look's answer is never claimed.
  EXPECT_FALSE(looked.success) << looked.message;
  EXPECT_NE(looked.message.find("not claimed, a rotated look's answer"), std::string::npos) << looked.message;
  EXPECT_NE(looked.message.find("turned 45 deg"), std::string::npos) << looked.message;
  EXPECT_EQ(stageCount(looked, "rotated looks"), 1);
  EXPECT_LT(rotationErrorDeg(looked.T_target_source, truth), 5.0);
  EXPECT_LT(translationErrorM(looked.T_target_source, truth), 0.1);

  // Unclaimed, the look's answer leaves the pair to the classical fallback, which
  // runs after it as after any rejection.
  RegistrationOptions looks_then_fallback = with_looks;
  looks_then_fallback.classical_fallback = true;
  const RegistrationResult after = alignWith(looks_then_fallback, source, target);
  EXPECT_EQ(stageCount(after, "rotated looks"), 1);
  EXPECT_GT(stageCount(after, "fallback ransac"), 0) << after.message;

  // Looks at frames that share no surface find nothing to claim either.
  const RegistrationResult nothing = alignWith(with_looks, test::shippedTumFrame(60), test::shippedTumFrame(165));
  EXPECT_FALSE(nothing.success) << nothing.message;
  EXPECT_EQ(stageCount(nothing, "rotated looks"), 1);

  // A look that passes stands only when the two frames, encoded once more turned
  // by half the look's rotation each way, lead back to the same pose. From the
  // truth they do; from 20 deg off (a near miss) the network, facing only that
  // residual turn, finds its way elsewhere, and the pose is not confirmed.
  const Registrar looking(with_looks);
  const PreparedFrame s = looking.prepare(source), t = looking.prepare(target);
  ASSERT_TRUE(s.colour_view);
  EXPECT_TRUE(looking.confirmsItself(s, t, looked.T_target_source));
  EXPECT_FALSE(looking.confirmsItself(s, t, test::makeTransform(20, {0, 1, 0}, {0, 0, 0}) * truth));
  EXPECT_FALSE(looking.confirmsItself(s, t, test::makeTransform(20, {1, 0, 0}, {0.1, 0, 0}) * truth));
  EXPECT_FALSE(plain.confirmsItself(plain.prepare(source), plain.prepare(target), truth)) << "no colour view";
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
  EXPECT_THROW(geometricScoreFromString("fitness"), InputError);
  for (const bool geometric : {false, true}) EXPECT_EQ(geometricScoreFromString(ransacScoreName(geometric)), geometric);
  RegistrationOptions bad_probe;
  bad_probe.uniqueness.probe_deg = -1.0;
  EXPECT_THROW(Registrar{bad_probe}, InputError);
  RegistrationOptions turned_too_far;
  turned_too_far.rotated_looks_deg = -1.0;
  EXPECT_THROW(Registrar{turned_too_far}, InputError);
  RegistrationOptions rewarding_free_space;
  rewarding_free_space.ransac.free_space_penalty = -1.0;
  EXPECT_THROW(Registrar{rewarding_free_space}, InputError);
  RegistrationOptions huge_consensus;
  huge_consensus.lgr.consensus.max_matches = -1;  // its bits cost the square: refused, not allocated
  EXPECT_THROW(Registrar{huge_consensus}, InputError);
  RegistrationOptions negative_seeds;
  negative_seeds.lgr.consensus.seeds = -3;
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
  // Half a metre away and turned, it does not; the message names every figure.
  const RegistrationResult far = registrar.refine(s, t, test::makeTransform(40, {0, 1, 0}, {0.5, 0, 0}) * truth);
  EXPECT_FALSE(far.success);
  EXPECT_NE(far.message.find("structure overlap"), std::string::npos) << far.message;
  EXPECT_NE(far.message.find("free-space violation"), std::string::npos) << far.message;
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
  EXPECT_NE(strict.message.find("colour agreement"), std::string::npos) << strict.message;
  // A frame without colours cannot be judged on them: the term lets it pass.
  RgbdFrame grey_a = a, grey_b = b;
  grey_a.color = cv::Mat();
  grey_b.color = cv::Mat();
  const RegistrationResult colourless =
      Registrar(options).refine(registrar.prepare(grey_a), registrar.prepare(grey_b), truth);
  EXPECT_TRUE(colourless.success) << colourless.message;
  EXPECT_TRUE(std::isnan(colourless.colour_agreement));
}

TEST(Registrar, OfCandidatesThatPassTheOneWhoseColoursAgreeIsKept) {
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(120);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  // A test lax enough for a slid pose to pass too, and ICP too short-sighted
  // (one pass at 1 cm) to slide it back: then only the evidence tells them apart.
  RegistrationOptions options;
  options.icp_distances = {0.01};
  options.max_rmse = 1.0;
  options.min_fitness = 0.0;
  options.max_free_space = 1.0;
  options.min_structure_overlap = 0.0;
  options.min_colour_agreement = -1.0;
  const Registrar registrar(options);
  const PreparedFrame s = registrar.prepare(a), t = registrar.prepare(b);
  const Eigen::Matrix4d slid = test::makeTransform(0, {0, 1, 0}, {0.08, 0, 0}) * truth;
  const Eigen::Matrix4d far = test::makeTransform(40, {0, 1, 0}, {0.5, 0, 0}) * truth;
  const RegistrationResult slid_alone = registrar.refine(s, t, slid);
  ASSERT_TRUE(slid_alone.success) << slid_alone.message;
  ASSERT_GT(translationErrorM(slid_alone.T_target_source, truth), 0.04);

  const RegistrationResult kept = registrar.refine(s, t, std::vector<Eigen::Matrix4d>{slid, truth, far});
  ASSERT_TRUE(kept.success) << kept.message;
  EXPECT_EQ(kept.hypothesis, 2);
  EXPECT_TRUE(kept.T_target_source.isApprox(registrar.refine(s, t, truth).T_target_source, 1e-9));
  EXPECT_GT(kept.colour_agreement, slid_alone.colour_agreement);
  EXPECT_NE(kept.message.find("hypothesis 2 of 3"), std::string::npos) << kept.message;
  // Listed first, the truth stays first; an empty list is an input error.
  EXPECT_EQ(registrar.refine(s, t, std::vector<Eigen::Matrix4d>{truth, slid}).hypothesis, 1);
  EXPECT_THROW(registrar.refine(s, t, std::vector<Eigen::Matrix4d>{}), InputError);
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

TEST(Registrar, WhenLgrFindsNoPoseRansacOverTheSameMatchesThenTheFallbackMay) {
  // LGR made to find nothing (no group is large enough, no agreeing sets): the network's matches
  // still hold the pose, and RANSAC over them (ransac_second_opinion) registers the
  // real frames; without it, the classical fallback does; with neither, the answer
  // says why there is none.
  RegistrationOptions options = networkLgrOptions();
  options.classical_fallback = false;
  options.lgr.min_group_size = 1000000;
  options.lgr.consensus.seeds = 0;
  options.ransac_second_opinion = true;
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(120);
  const Eigen::Matrix4d truth = b.pose->inverse() * *a.pose;
  const RegistrationResult r = alignWith(options, a, b);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.front_end, "cmhanet");
  EXPECT_NE(r.message.find("RANSAC over the network's matches"), std::string::npos) << r.message;
  EXPECT_LT(rotationErrorDeg(r.T_target_source, truth), 5.0);
  EXPECT_LT(translationErrorM(r.T_target_source, truth), 0.1);
  EXPECT_EQ(stageCount(r, "second opinion ransac"), 1);

  options.ransac_second_opinion = false;
  const RegistrationResult nothing = alignWith(options, a, b);
  EXPECT_FALSE(nothing.success);
  EXPECT_NE(nothing.message.find("no consensus"), std::string::npos) << nothing.message;
  EXPECT_EQ(stageCount(nothing, "second opinion ransac"), 0);

  options.classical_fallback = true;
  const RegistrationResult classical = alignWith(options, a, b);
  ASSERT_TRUE(classical.success) << classical.message;
  EXPECT_EQ(classical.front_end, "classical (fallback)");
  EXPECT_LT(rotationErrorDeg(classical.T_target_source, truth), 5.0);
}

TEST(Registrar, ARejectedLgrPoseGetsARefinedLgrSecondOpinionThatIsJudgedAlike) {
  // The success test made impossible to pass (min_inliers): LGR's pose on real
  // frames is rejected, so LGR with refined candidates (refined_second_opinion)
  // tries over the same matches, is judged by the same test, and its rejection is
  // reported beside the first; off, it never runs.
  RegistrationOptions options = networkLgrOptions();
  options.classical_fallback = false;
  options.min_inliers = 1000000;
  options.refined_second_opinion = true;
  const RgbdFrame a = test::shippedFrame(100), b = test::shippedFrame(120);
  const RegistrationResult r = alignWith(options, a, b);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("LGR with refined candidates over the same matches: rejected"), std::string::npos)
      << r.message;
  EXPECT_EQ(stageCount(r, "second opinion refined lgr"), 1);

  options.refined_second_opinion = false;
  const RegistrationResult plain = alignWith(options, a, b);
  EXPECT_FALSE(plain.success);
  EXPECT_EQ(plain.message.find("refined candidates"), std::string::npos) << plain.message;
  EXPECT_EQ(stageCount(plain, "second opinion refined lgr"), 0);
}
