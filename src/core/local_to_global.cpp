#include <cmath>
#include <map>

#include "cmhanet/estimators.hpp"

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
  double best_support = 0.0;
  for (const auto& [group, members] : groups) {
    if (static_cast<int>(members.size()) < options.min_group_size) continue;
    const auto T = weightedSvd(correspondences, members);
    if (!T) continue;
    ++result.iterations;
    auto inliers = inlierIndices(correspondences, *T, options.acceptance_radius);
    const double votes = support(inliers);
    if (votes > best_support) {
      best_support = votes;
      result.T_target_source = *T;
      result.inliers = std::move(inliers);
    }
  }
  if (result.inliers.size() < 3) return result;

  // Global refinement: weighted SVD over the inliers of the current estimate.
  const double shrink =
      options.refinement_radius > 0.0 && options.refinement_steps > 1
          ? std::pow(options.refinement_radius / options.acceptance_radius, 1.0 / (options.refinement_steps - 1))
          : 1.0;
  double radius = options.acceptance_radius;
  for (int step = 0; step < options.refinement_steps; ++step, radius *= shrink) {
    const auto refit = weightedSvd(correspondences, result.inliers);
    if (!refit) break;
    const auto inliers = inlierIndices(correspondences, *refit, radius);
    if (inliers.size() < 3) break;  // keep the last estimate with enough support
    result.T_target_source = *refit;
    result.inliers = inliers;
  }
  result.valid = result.inliers.size() >= 3;
  return result;
}

}  // namespace cmhanet
