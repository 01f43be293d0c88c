#pragma once
// Rigid-transform estimators over correspondences: weighted SVD (Kabsch),
// RANSAC with an edge-length pre-check, and local-to-global registration (LGR).
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "cmhanet/features/correspondence.hpp"
#include "cmhanet/geometry/kdtree.hpp"
#include "cmhanet/geometry/point_cloud.hpp"
#include "cmhanet/geometry/visibility.hpp"

namespace cmhanet {

/// Weighted least-squares rigid transform (Kabsch/Umeyama without scale) that
/// maps sources onto targets. Empty when fewer than 3 correspondences carry
/// weight or the points are degenerate (collinear).
std::optional<Eigen::Matrix4d> weightedSvd(const Correspondences& correspondences);

/// Same, over the listed subset.
std::optional<Eigen::Matrix4d> weightedSvd(const Correspondences& correspondences, const std::vector<int>& subset);

/// A pose and the correspondences that agree with it.
struct PoseHypothesis {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  std::vector<int> inliers;  ///< indices into the correspondences
};

struct EstimateResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  std::vector<int> inliers;  ///< indices into the correspondences
  int iterations = 0;
  bool valid = false;
};

struct RansacOptions {
  double inlier_threshold = 0.075;  ///< metres
  double edge_length_ratio = 0.9;   ///< min ratio of matching edge lengths in a sample
  int max_iterations = 100000;
  double confidence = 0.999;
  unsigned seed = 42;
  int threads = 2;
  /// What a match with Correspondence::on_planes counts for in a model's support
  /// (as LgrOptions::plane_vote); 1: every inlier counts alike.
  double plane_vote = 1.0;
};

/// RANSAC over 3-correspondence samples; a sample whose edge lengths disagree
/// (ratio below edge_length_ratio) is dropped before any model is fitted. The
/// best model is refitted on its inliers.
EstimateResult ransac(const Correspondences& correspondences, const RansacOptions& options = {});

/// Candidate poses from consistent sets of matches (consensusPoses).
struct ConsensusOptions {
  int seeds = 100;                ///< at most this many poses; 0: none
  double length_threshold = 0.1;  ///< metres: two matches agree when their end-to-end lengths differ by less
  int set_size = 40;              ///< each seed's set: itself and this many agreeing matches
  int max_matches = 1000;         ///< only the most confident this many (the agreement bits cost their square)
};

/// One pose per seed, over the max_matches most confident matches: the weighted SVD
/// over a seed match and the agreeing matches that share most agreeing matches with
/// it (second-order spatial compatibility, after SC2-PCR). Seeds go by how many
/// matches agree with them; a match already in an earlier seed's set is not a seed
/// again. The agreement bits are computed on `threads` threads (the same answers on
/// any number).
std::vector<Eigen::Matrix4d> consensusPoses(const Correspondences& matches, const ConsensusOptions& options,
                                            int threads = 1);

struct LgrOptions {
  double acceptance_radius = 0.05;  ///< tau_a: inlier threshold over all correspondences
  int min_group_size = 3;           ///< groups with fewer correspondences give no candidate
  int refinement_steps = 5;
  /// What a match with Correspondence::on_planes counts for in a candidate's
  /// support (others count 1): near 0, the structure off the planes picks the
  /// pose and plane matches only break ties, so a scene that is one textured
  /// wall still registers; on the training scenes the network alone registers more
  /// pairs with it near 0 than at 1, every claim right.
  /// Why: doc/decisions/model-plane-vote.md
  double plane_vote = 0.01;
  /// Candidates' inliers and the consensus bits run on this many threads (the
  /// same answers on any number).
  int threads = 1;
  /// Candidates beside the groups' own: consensusPoses over the matches
  /// (consensus.seeds 0: none). A group's pose comes from one patch and is often
  /// tens of degrees off even when its matches are right; a consistent set spans
  /// the overlap. Ranked and refined like the groups' poses. On by default: chosen
  /// on the training scenes only (network alone), it registers more of every
  /// tuning set with every claim right, for a few ms of LGR a pair.
  /// Why: doc/decisions/model-lgr-consensus.md
  ConsensusOptions consensus;
};

/// Local-to-global registration: one weighted-SVD candidate per group, keep the
/// one with most inliers over all correspondences, then refine on its inliers.
EstimateResult localToGlobal(const Correspondences& correspondences, const LgrOptions& options = {});

}  // namespace cmhanet
