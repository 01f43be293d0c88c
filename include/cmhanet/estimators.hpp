#pragma once
// Rigid-transform estimators over correspondences: weighted SVD (Kabsch),
// RANSAC with an edge-length pre-check, and local-to-global registration (LGR).
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "cmhanet/correspondence.hpp"
#include "cmhanet/kdtree.hpp"
#include "cmhanet/point_cloud.hpp"
#include "cmhanet/visibility.hpp"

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
  /// Runners-up, best supported first, each distinct from the estimate and from
  /// each other (LgrOptions::hypotheses): what a caller tries when the estimate
  /// fails its own test.
  std::vector<PoseHypothesis> alternatives;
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
  /// With a RansacGeometry: a model scores the share of the source grid it lays
  /// within inlier_threshold of the target grid (Open3D's fitness, ties by the
  /// smaller residual), not its count of agreeing matches, and a sample whose
  /// model leaves one of its own matches beyond the threshold is dropped. The
  /// correspondence inlier ratio still sets the adaptive stop. Through another
  /// lens, or at low overlap, FPFH's few true matches lose a count to chance
  /// consensus among the wrong ones, while the pose they give explains the most
  /// geometry. Off: it registers more of the tuning sets, but on scenes of flat
  /// faces without texture poses that slide the faces along each other explain as
  /// much geometry as the truth, and the score takes them.
  /// Why: doc/decisions/model-ransac-geometric-score.md
  bool geometric_score = false;
  /// With the geometric score and RansacGeometry::target_seen: each source grid
  /// point the model puts clearly in front of what the target camera saw (space it
  /// saw through: FreeSpaceGrid) costs this many fitting points. Fitness alone
  /// prefers a pose that lays the big planes onto each other (a floor slid along
  /// itself, a wall turned over), and such a pose puts the rest in free space. 3
  /// registers about as many training pairs as any larger penalty without losing
  /// synthetic views. Why: doc/decisions/model-ransac-geometric-score.md
  double free_space_penalty = 3.0;
};

/// What RansacOptions::geometric_score scores against: the two frames' feature
/// grids (the correspondences' points come from them).
struct RansacGeometry {
  const Points& source;
  const PointKdTree& target;                   ///< over the target's grid
  const FreeSpaceGrid* target_seen = nullptr;  ///< what the target camera saw (free_space_penalty)
};

/// RANSAC over 3-correspondence samples; a sample whose edge lengths disagree
/// (ratio below edge_length_ratio) is dropped before any model is fitted. The
/// best model is refitted on its inliers. `geometry` is read only with
/// RansacOptions::geometric_score.
EstimateResult ransac(const Correspondences& correspondences, const RansacOptions& options = {},
                      const RansacGeometry* geometry = nullptr);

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
  /// The refinement's last inlier radius: its steps shrink geometrically from
  /// acceptance_radius to this (0: no shrinking; CLI --lgr-refine-radius). Not used
  /// by default: it gains nothing on the training scenes, so their rule does not
  /// take it. Why: doc/decisions/model-lgr-refine-radius.md
  double refinement_radius = 0.0;
  /// What a match with Correspondence::on_planes counts for in a candidate's
  /// support (others count 1): near 0, the structure off the planes picks the
  /// pose and plane matches only break ties, so a scene that is one textured
  /// wall still registers; on the training scenes the network alone registers more
  /// pairs with it near 0 than at 1, every claim right.
  /// Why: doc/decisions/model-plane-vote.md
  double plane_vote = 0.01;
  /// Refine every candidate (the refinement below) before ranking them, instead
  /// of ranking the groups' raw local poses and refining the winner. A group's
  /// pose comes from one patch pair (about 16 points, often on one flat face) and
  /// can be tens of degrees off even when its matches are right; refined over its
  /// inliers among all matches it collects the support the truth has. Costs one
  /// refinement per group instead of per kept pose.
  bool refine_candidates = false;
  /// Candidates' inliers, their refinement (refine_candidates) and the consensus
  /// bits run on this many threads (the same answers on any number).
  int threads = 1;
  /// How many distinct poses to return (the estimate and hypotheses - 1
  /// alternatives), each refined alike. Two poses are distinct when they differ
  /// by more than distinct_deg or distinct_m. The Registrar judges the
  /// alternatives when the estimate fails its success test. Off (1) by default:
  /// the success test was fitted on one answer per pair, and every runner-up
  /// judged is one more chance for a wrong pose it cannot tell from the truth
  /// to pass (the training scenes have too few such poses to refit it): more
  /// hypotheses gain a few training-scene claims but make wrong ones on unseen
  /// scenes. Why: doc/decisions/model-lgr-runners-up.md
  int hypotheses = 1;
  /// Candidates beside the groups' own: consensusPoses over the matches
  /// (consensus.seeds 0: none). A group's pose comes from one patch and is often
  /// tens of degrees off even when its matches are right; a consistent set spans
  /// the overlap. Ranked and refined like the groups' poses. On by default: chosen
  /// on the training scenes only (network alone), it registers more of every
  /// tuning set with every claim right, for a few ms of LGR a pair.
  /// Why: doc/decisions/model-lgr-consensus.md
  ConsensusOptions consensus;
  double distinct_deg = 10.0;
  double distinct_m = 0.2;
};

/// Local-to-global registration: one weighted-SVD candidate per group, keep the
/// one with most inliers over all correspondences, then refine on its inliers.
/// The next best distinct candidates, refined alike, are the alternatives.
EstimateResult localToGlobal(const Correspondences& correspondences, const LgrOptions& options = {});

}  // namespace cmhanet
