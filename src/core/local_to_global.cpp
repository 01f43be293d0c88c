#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>

#include "cmhanet/estimation/estimators.hpp"
#include "cmhanet/registration/metrics.hpp"

namespace cmhanet {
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
  const auto refine = [&](PoseHypothesis pose) {
    for (int step = 0; step < options.refinement_steps; ++step) {
      const auto refit = weightedSvd(correspondences, pose.inliers);
      if (!refit) break;
      auto inliers = inlierIndices(correspondences, *refit, options.acceptance_radius);
      if (inliers.size() < 3) break;  // keep the last estimate with enough support
      // The same inliers refit to the same pose: every later step would repeat
      // this one, so stopping changes no answer.
      const bool converged = inliers == pose.inliers;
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
  std::vector<Candidate> candidates;
  for (auto& pose : poses) {
    const double votes = support(pose.inliers);
    if (votes > 0.0) candidates.push_back({votes, std::move(pose)});
  }
  // Most support first; equal support keeps group order.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.support > b.support; });

  // The best supported candidate, refined; too weakly supported, it is reported but not valid.
  if (candidates.empty()) return result;
  const PoseHypothesis& best = candidates.front().pose;
  if (best.inliers.size() < 3) {
    result.T_target_source = best.T_target_source;
    result.inliers = best.inliers;
    return result;
  }
  PoseHypothesis refined = refine(best);
  result.T_target_source = refined.T_target_source;
  result.inliers = std::move(refined.inliers);
  result.valid = result.inliers.size() >= 3;
  return result;
}

}  // namespace cmhanet
