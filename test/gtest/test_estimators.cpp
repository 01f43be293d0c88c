#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "cmhanet/estimation/compatibility_bits.hpp"
#include "cmhanet/estimation/estimators.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

namespace {

// Real points of a shipped frame matched to themselves under T, with noise.
Correspondences exactMatches(const Points& source, const Eigen::Matrix4d& T, float noise, std::mt19937& rng) {
  std::normal_distribution<float> gauss(0.f, noise);
  const Points target = transformPoints(source, T);
  Correspondences c(source.rows());
  for (Eigen::Index i = 0; i < source.rows(); ++i) {
    c[i].source = source.row(i).transpose();
    c[i].target = target.row(i).transpose() + Eigen::Vector3f(gauss(rng), gauss(rng), gauss(rng));
  }
  return c;
}

Correspondence randomOutlier(const Points& source, std::mt19937& rng) {
  std::uniform_int_distribution<int> pick(0, static_cast<int>(source.rows()) - 1);
  Correspondence c;
  c.source = source.row(pick(rng)).transpose();
  c.target = source.row(pick(rng)).transpose();  // a wrong point of the same scene
  return c;
}

const Eigen::Matrix4d kTruth = test::makeTransform(25.0, {0.3, 1.0, 0.2}, {0.4, -0.1, 0.25});

// An estimate within 1 deg and 2 cm of kTruth.
::testing::AssertionResult atTruth(const EstimateResult& r) {
  if (!r.valid) return ::testing::AssertionFailure() << "no estimate";
  const double deg = rotationErrorDeg(r.T_target_source, kTruth), m = translationErrorM(r.T_target_source, kTruth);
  if (deg < 1.0 && m < 0.02) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << deg << " deg, " << m << " m from the truth";
}

}  // namespace

TEST(WeightedSvd, RecoversKnownTransform) {
  std::mt19937 rng(1);
  const Points source = test::shippedPoints(100, 0.1f);
  const auto T = weightedSvd(exactMatches(source, kTruth, 0.f, rng));
  ASSERT_TRUE(T);
  EXPECT_LT(rotationErrorDeg(*T, kTruth), 1e-3);
  EXPECT_LT(translationErrorM(*T, kTruth), 1e-5);
}

TEST(WeightedSvd, ZeroWeightIgnoresOutliers) {
  std::mt19937 rng(2);
  const Points source = test::shippedPoints(100, 0.1f);
  Correspondences c = exactMatches(source, kTruth, 0.f, rng);
  for (int k = 0; k < 50; ++k) {
    c.push_back(randomOutlier(source, rng));
    c.back().weight = 0.f;
  }
  const auto T = weightedSvd(c);
  ASSERT_TRUE(T);
  EXPECT_LT(rotationErrorDeg(*T, kTruth), 1e-3);
  for (auto& m : c) m.weight = 1.f;  // with the outliers counted it must be off
  EXPECT_GT(rotationErrorDeg(*weightedSvd(c), kTruth), 0.1);
}

TEST(WeightedSvd, RejectsDegenerateInput) {
  Correspondences line(5);
  for (int k = 0; k < 5; ++k) line[k].source = line[k].target = Eigen::Vector3f(0.1f * k, 0, 0);
  EXPECT_FALSE(weightedSvd(line));
  EXPECT_FALSE(weightedSvd(Correspondences(2)));
}

TEST(Ransac, SurvivesSeventyPercentOutliers) {
  std::mt19937 rng(3);
  const Points source = test::shippedPoints(100, 0.08f);
  Correspondences c = exactMatches(source.topRows(300), kTruth, 0.01f, rng);
  const size_t inliers = c.size();
  while (c.size() < inliers * 10 / 3) c.push_back(randomOutlier(source, rng));  // 70 % outliers
  std::shuffle(c.begin(), c.end(), rng);
  RansacOptions options;
  options.inlier_threshold = 0.05;
  const EstimateResult r = ransac(c, options);
  EXPECT_TRUE(atTruth(r));
  EXPECT_GE(r.inliers.size(), inliers * 9 / 10);
  EXPECT_LT(r.iterations, options.max_iterations);  // adaptive stop kicked in
}

TEST(Ransac, IsDeterministicAcrossThreadCounts) {
  std::mt19937 rng(4);
  const Points source = test::shippedPoints(100, 0.08f);
  Correspondences c = exactMatches(source.topRows(100), kTruth, 0.01f, rng);
  for (int k = 0; k < 200; ++k) c.push_back(randomOutlier(source, rng));
  RansacOptions one;
  one.threads = 1;
  RansacOptions two = one;
  two.threads = 2;
  EXPECT_TRUE(ransac(c, one).T_target_source.isApprox(ransac(c, two).T_target_source));
}

TEST(LocalToGlobal, PicksTheConsistentGroup) {
  std::mt19937 rng(5);
  const Points source = test::shippedPoints(100, 0.08f);
  Correspondences c;
  // Groups 1-4: correct patches of 20; groups 5-14: wrong patches of 20.
  for (int g = 1; g <= 14; ++g) {
    for (int k = 0; k < 20; ++k) {
      Correspondence m;
      if (g <= 4) {
        const int i = (g * 20 + k) % static_cast<int>(source.rows());
        m = exactMatches(source.middleRows(i, 1), kTruth, 0.005f, rng)[0];
      } else {
        m = randomOutlier(source, rng);
      }
      m.group = g;
      c.push_back(m);
    }
  }
  c.push_back(c[0]);
  c.back().group = 99;  // a group below min_group_size gives no candidate
  LgrOptions groups_only;
  groups_only.consensus.seeds = 0;
  const EstimateResult r = localToGlobal(c, groups_only);
  EXPECT_TRUE(atTruth(r));
  EXPECT_EQ(r.iterations, 14);  // one candidate per group of >= 3
  EXPECT_GE(r.inliers.size(), 70u);
  const EstimateResult with_consensus = localToGlobal(c, LgrOptions{});
  EXPECT_TRUE(atTruth(with_consensus));
  EXPECT_GT(with_consensus.iterations, 14);  // and the consensus sets' poses
}

namespace {

// A floor matched to the floor fits many poses: here 120 such matches agree on
// `wrong` (the right pose turned 20 deg and slid 0.4 m) and 40 off the plane on the
// right one, in eight groups of 20 each spread over the frame.
Correspondences planeMatchesOutnumberingTheStructure(const Eigen::Matrix4d& wrong) {
  std::mt19937 rng(6);
  const Points source = test::shippedPoints(160, 0.05f);
  Correspondences c;
  for (int g = 1; g <= 8; ++g) {
    const bool on_planes = g > 2;
    for (int k = 0; k < 20; ++k) {
      const int i = (k * 8 + g - 1) % static_cast<int>(source.rows());
      Correspondence m = exactMatches(source.middleRows(i, 1), on_planes ? wrong : kTruth, 0.005f, rng)[0];
      m.group = g;
      m.on_planes = on_planes;
      c.push_back(m);
    }
  }
  return c;
}

const Eigen::Matrix4d kFloorTurn = kTruth * test::makeTransform(20.0, {0.0, 1.0, 0.0}, {0.4, 0.0, 0.0});

}  // namespace

TEST(LocalToGlobal, MatchesOfPlaneToPlaneDoNotOutvoteTheStructure) {
  const Correspondences c = planeMatchesOutnumberingTheStructure(kFloorTurn);
  LgrOptions as_any_other;
  as_any_other.plane_vote = 1.0;
  const EstimateResult outvoted = localToGlobal(c, as_any_other);
  ASSERT_TRUE(outvoted.valid);
  EXPECT_LT(rotationErrorDeg(outvoted.T_target_source, kFloorTurn), 1.0);

  const EstimateResult r = localToGlobal(c, LgrOptions{});
  EXPECT_TRUE(atTruth(r));
  EXPECT_EQ(r.inliers.size(), 40u);  // the refinement keeps to the structure's pose
}

TEST(Ransac, PlaneMatchesCountedForLessDoNotOutvoteTheStructure) {
  // RANSAC's default counts every inlier alike: the plane matches win. At the
  // network's plane_vote (0.01) the 40 matches off the plane pick the pose.
  const Correspondences c = planeMatchesOutnumberingTheStructure(kFloorTurn);
  const EstimateResult outvoted = ransac(c, RansacOptions{});
  ASSERT_TRUE(outvoted.valid);
  EXPECT_LT(rotationErrorDeg(outvoted.T_target_source, kFloorTurn), 1.0);

  RansacOptions counted_less;
  counted_less.plane_vote = LgrOptions{}.plane_vote;
  const EstimateResult r = ransac(c, counted_less);
  EXPECT_TRUE(atTruth(r));
  EXPECT_EQ(r.inliers.size(), 40u);
}

namespace {

// 30 patches of 4 right matches whose own pose is 25 deg off (each patch's targets
// turned about its centre, as a small flat patch's pose is), and one group of 60
// that agree on a wrong pose: ranked raw, the wrong group has the most support.
Correspondences turnedPatchesAndAWrongGroup() {
  std::mt19937 rng(11);
  const Points source = test::shippedPoints(100, 0.05f);
  EXPECT_GE(source.rows(), 400);
  Correspondences c;
  std::uniform_real_distribution<double> axis(-1.0, 1.0);
  for (int g = 0; g < 30; ++g) {
    const Eigen::Index seed = g * (source.rows() / 40);
    std::vector<std::pair<float, Eigen::Index>> nearest;  // the seed and its 3 nearest points: a patch
    for (Eigen::Index i = 0; i < source.rows(); ++i) nearest.push_back({(source.row(i) - source.row(seed)).norm(), i});
    std::partial_sort(nearest.begin(), nearest.begin() + 4, nearest.end());
    const Eigen::Vector3d centre = (kTruth * source.row(seed).transpose().cast<double>().homogeneous()).head<3>();
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d(axis(rng), axis(rng), axis(rng)).normalized())
            .toRotationMatrix();
    for (int k = 0; k < 4; ++k) {
      Correspondence m = exactMatches(source.middleRows(nearest[k].second, 1), kTruth, 0.0f, rng)[0];
      m.target = (turn * (m.target.cast<double>() - centre) + centre).cast<float>();
      m.group = g;
      c.push_back(m);
    }
  }
  const Eigen::Matrix4d wrong = test::makeTransform(55.0, {0.3, 1.0, 0.2}, {0.9, -0.1, 0.25});
  for (Eigen::Index i = 0; i < 60; ++i) {
    Correspondence m = exactMatches(source.middleRows(source.rows() - 1 - 6 * i, 1), wrong, 0.005f, rng)[0];
    m.group = 100;
    c.push_back(m);
  }
  return c;
}

}  // namespace

TEST(LocalToGlobal, ConsensusCandidatesFindThePoseNoPatchGivesAlone) {
  // The same matches: no patch's own pose is right, but the 120 right matches agree
  // on their lengths, and a set of them gives the truth as a candidate of its own.
  const Correspondences c = turnedPatchesAndAWrongGroup();
  LgrOptions groups_only;
  groups_only.acceptance_radius = 0.1;
  groups_only.consensus.seeds = 0;
  EXPECT_FALSE(atTruth(localToGlobal(c, groups_only)));
  LgrOptions with_consensus = groups_only;
  with_consensus.consensus = LgrOptions{}.consensus;
  ASSERT_GT(with_consensus.consensus.seeds, 0);  // on by default
  const EstimateResult r = localToGlobal(c, with_consensus);
  EXPECT_TRUE(atTruth(r));
  EXPECT_GE(r.inliers.size(), 110u);
  with_consensus.threads = 2;  // the agreement bits and the inliers on two threads: the same answer
  const EstimateResult two = localToGlobal(c, with_consensus);
  EXPECT_EQ(two.T_target_source, r.T_target_source);
  EXPECT_EQ(two.inliers, r.inliers);
}

TEST(ConsensusPoses, AgreeingMatchesAmongOutliersGiveThePose) {
  // 60 right matches and 300 wrong ones of the same scene, no groups. The right ones
  // are the most confident, so a cap below the total keeps them.
  std::mt19937 rng(12);
  const Points source = test::shippedPoints(100, 0.05f);
  Correspondences c = exactMatches(source.topRows(60), kTruth, 0.005f, rng);
  for (int k = 0; k < 300; ++k) {
    c.push_back(randomOutlier(source, rng));
    c.back().weight = 0.5f;
  }
  ConsensusOptions options;
  options.seeds = 20;
  options.max_matches = 200;
  const auto poses = consensusPoses(c, options);
  ASSERT_FALSE(poses.empty());
  ASSERT_LE(poses.size(), 20u);
  EXPECT_TRUE(std::any_of(poses.begin(), poses.end(), [](const Eigen::Matrix4d& T) {
    return rotationErrorDeg(T, kTruth) < 1.0 && translationErrorM(T, kTruth) < 0.02;
  }));
  const auto two = consensusPoses(c, options, 2);
  ASSERT_EQ(two.size(), poses.size());
  for (size_t k = 0; k < poses.size(); ++k) EXPECT_EQ(two[k], poses[k]);
  options.seeds = 0;
  EXPECT_TRUE(consensusPoses(c, options).empty());
  EXPECT_TRUE(consensusPoses(Correspondences(2), ConsensusOptions{}).empty());
}

TEST(CompatibilityBits, EveryPairAsItsLengthsSay) {
  // 300 matches (four whole 64-column blocks and part of a fifth), right and wrong:
  // each bit against the lengths computed directly, on one thread and on two, with
  // AVX2 where the CPU has it and without.
  std::mt19937 rng(14);
  const Points source = test::shippedPoints(100, 0.05f);
  Correspondences c = exactMatches(source.topRows(120), kTruth, 0.005f, rng);
  while (c.size() < 300) c.push_back(randomOutlier(source, rng));
  const float threshold = 0.1f;
  const CompatibilityBits bits(c, threshold), two(c, threshold, 2), portable(c, threshold, 1, false);
  ASSERT_EQ(bits.size(), 300);
  int agreeing = 0, at_the_edge = 0;
  for (int i = 0; i < 300; ++i) {
    EXPECT_EQ(bits.degree(i), static_cast<int>(bits.members(i).size()));
    for (int j = 0; j < 300; ++j) {
      ASSERT_EQ(bits.agree(i, j), two.agree(i, j)) << i << " " << j;
      ASSERT_EQ(bits.agree(i, j), portable.agree(i, j)) << i << " " << j;
      ASSERT_EQ(bits.agree(i, j), bits.agree(j, i)) << i << " " << j;
      const double gap = std::abs((c[i].source - c[j].source).cast<double>().norm() -
                                  (c[i].target - c[j].target).cast<double>().norm());
      if (i == j) {
        EXPECT_FALSE(bits.agree(i, j));
      } else if (std::abs(gap - threshold) < 1e-5) {
        ++at_the_edge;  // float rounding may go either way
      } else {
        ASSERT_EQ(bits.agree(i, j), gap < threshold) << i << " " << j << " gap " << gap;
        agreeing += gap < threshold;
      }
    }
  }
  EXPECT_GE(agreeing, 120 * 119);  // the right matches agree with each other
  EXPECT_LT(at_the_edge, 10);
  std::vector<std::pair<int, int>> counts;
  bits.common(0, {1, 2, 299}, counts);
  ASSERT_EQ(counts.size(), 3u);
  for (const auto& [count, j] : counts) {
    int both = 0;
    for (int k = 0; k < 300; ++k) both += bits.agree(0, k) && bits.agree(j, k);
    EXPECT_EQ(count, both) << j;
  }
}

TEST(InlierIndices, EachResidualAsEigenComputesIt) {
  // The vectorised residuals keep Eigen's order of sums, so no inlier set changes
  // against `(R * s + t - q).squaredNorm() < threshold^2`; noise of the threshold's
  // size puts many matches right at its edge.
  std::mt19937 rng(13);
  const Points source = test::shippedPoints(100, 0.02f);
  ASSERT_GE(source.rows(), 700 + 13 * 19);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix4d T = kTruth * test::makeTransform(9.0 * trial, {0.2, 1.0, -0.4}, {0.01 * trial, 0.0, 0.1});
    const Correspondences c = exactMatches(source.topRows(700 + 13 * trial), T, 0.05f, rng);
    const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f t = T.topRightCorner<3, 1>().cast<float>();
    std::vector<int> expected;
    for (size_t k = 0; k < c.size(); ++k)
      if ((R * c[k].source + t - c[k].target).squaredNorm() < static_cast<float>(0.05 * 0.05))
        expected.push_back(static_cast<int>(k));
    ASSERT_GT(expected.size(), 50u);
    ASSERT_LT(expected.size(), c.size() - 50);
    EXPECT_EQ(inlierIndices(c, T, 0.05), expected);
  }
}
