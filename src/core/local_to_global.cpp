#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>

#include "cmhanet/estimators.hpp"
#include "cmhanet/metrics.hpp"

namespace cmhanet {
namespace {

bool distinct(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b, const LgrOptions& options) {
  return posesApart(a, b, options.distinct_deg, options.distinct_m);
}

}  // namespace

EstimateResult localToGlobal(const Correspondences& correspondences, const LgrOptions& options) {
  EstimateResult result;
  std::map<int, std::vector<int>> groups;  // ordered: ties go to the lowest group id
  for (size_t k = 0; k < correspondences.size(); ++k) groups[correspondences[k].group].push_back(static_cast<int>(k));

  // A candidate's support: its inliers, plane matches counting plane_vote.
  const auto support = [&](const std::vector<int>& inliers) {
    double sum = 0.0;
    for (int k : inliers) sum += correspondences[k].on_planes ? options.plane_vote : 1.0;
    return sum;
  };
  // Global refinement: weighted SVD over the inliers of the current estimate.
  const double shrink =
      options.refinement_radius > 0.0 && options.refinement_steps > 1
          ? std::pow(options.refinement_radius / options.acceptance_radius, 1.0 / (options.refinement_steps - 1))
          : 1.0;
  const auto refine = [&](PoseHypothesis pose) {
    double radius = options.acceptance_radius;
    for (int step = 0; step < options.refinement_steps; ++step, radius *= shrink) {
      const auto refit = weightedSvd(correspondences, pose.inliers);
      if (!refit) break;
      auto inliers = inlierIndices(correspondences, *refit, radius);
      if (inliers.size() < 3) break;  // keep the last estimate with enough support
      // At a fixed radius, the same inliers refit to the same pose: every later step
      // would repeat this one, so stopping changes no answer.
      const bool converged = shrink == 1.0 && inliers == pose.inliers;
      pose.T_target_source = *refit;
      pose.inliers = std::move(inliers);
      if (converged) break;
    }
    return pose;
  };

  struct Candidate {
    double support;
    PoseHypothesis pose;
  };
  std::vector<PoseHypothesis> poses;  // one per group large enough, in group order, then the consensus poses
  for (const auto& [group, members] : groups) {
    if (static_cast<int>(members.size()) < options.min_group_size) continue;
    const auto T = weightedSvd(correspondences, members);
    if (!T) continue;
    poses.push_back({*T, {}});
  }
  for (const auto& T : consensusPoses(correspondences, options.consensus, options.threads)) poses.push_back({T, {}});
  result.iterations = static_cast<int>(poses.size());
  // Each pose's inliers on their own, so the thread count changes no answer.
#pragma omp parallel for num_threads(std::max(1, options.threads)) schedule(static)
  for (int k = 0; k < static_cast<int>(poses.size()); ++k)
    poses[k].inliers = inlierIndices(correspondences, poses[k].T_target_source, options.acceptance_radius);
  if (options.refine_candidates) {
    // Each pose is refined on its own, so the thread count changes no answer.
#pragma omp parallel for num_threads(std::max(1, options.threads)) schedule(dynamic, 4)
    for (int k = 0; k < static_cast<int>(poses.size()); ++k)
      if (poses[k].inliers.size() >= 3) poses[k] = refine(std::move(poses[k]));
  }
  std::vector<Candidate> candidates;
  for (auto& pose : poses) {
    const double votes = support(pose.inliers);
    if (votes > 0.0) candidates.push_back({votes, std::move(pose)});
  }
  // Most support first; equal support keeps group order.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.support > b.support; });

  std::vector<PoseHypothesis> kept;  // best first, refined, pairwise distinct
  const auto far_from_kept = [&](const Eigen::Matrix4d& T) {
    return std::all_of(kept.begin(), kept.end(),
                       [&](const PoseHypothesis& k) { return distinct(k.T_target_source, T, options); });
  };
  for (const auto& candidate : candidates) {
    if (static_cast<int>(kept.size()) >= std::max(1, options.hypotheses)) break;
    if (candidate.pose.inliers.size() < 3) break;  // sorted: no later one has more support
    if (!far_from_kept(candidate.pose.T_target_source)) continue;
    PoseHypothesis refined = options.refine_candidates ? candidate.pose : refine(candidate.pose);
    if (kept.empty() || far_from_kept(refined.T_target_source)) kept.push_back(std::move(refined));
  }
  if (kept.empty()) {
    if (!candidates.empty()) {  // the best candidate, too weakly supported to use
      result.T_target_source = candidates.front().pose.T_target_source;
      result.inliers = candidates.front().pose.inliers;
    }
    return result;
  }
  result.T_target_source = kept.front().T_target_source;
  result.inliers = std::move(kept.front().inliers);
  result.alternatives.assign(std::make_move_iterator(kept.begin() + 1), std::make_move_iterator(kept.end()));
  result.valid = result.inliers.size() >= 3;
  return result;
}

}  // namespace cmhanet
