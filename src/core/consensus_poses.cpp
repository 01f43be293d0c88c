// Candidate poses from spatially consistent sets of matches (second-order spatial
// compatibility, after SC2-PCR: Chen et al., CVPR 2022). A rigid motion keeps
// distances, so two right matches agree on the length between their ends; a set of
// matches that pairwise agree, and share many agreeing matches, is spread over the
// whole overlap instead of one 16-point patch.
#include <algorithm>
#include <numeric>

#include "cmhanet/estimation/compatibility_bits.hpp"
#include "cmhanet/estimation/estimators.hpp"

namespace cmhanet {
namespace {

// The most confident matches, at most `count`, in their own order: the agreement
// bits cost the square of their number.
Correspondences mostConfident(const Correspondences& matches, int count) {
  if (static_cast<int>(matches.size()) <= count) return matches;
  std::vector<int> order(matches.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return matches[a].weight > matches[b].weight; });
  order.resize(count);
  std::sort(order.begin(), order.end());
  Correspondences kept;
  kept.reserve(count);
  for (int k : order) kept.push_back(matches[k]);
  return kept;
}

}  // namespace

std::vector<Eigen::Matrix4d> consensusPoses(const Correspondences& all_matches, const ConsensusOptions& options,
                                            int threads) {
  std::vector<Eigen::Matrix4d> poses;
  if (options.seeds <= 0 || all_matches.size() < 3) return poses;
  const Correspondences matches = mostConfident(all_matches, std::max(3, options.max_matches));
  const CompatibilityBits bits(matches, static_cast<float>(options.length_threshold), threads);

  const int n = static_cast<int>(matches.size());
  std::vector<int> degree(n), order(n);
  for (int k = 0; k < n; ++k) degree[k] = bits.degree(k);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return degree[a] > degree[b]; });

  // A match in an earlier seed's set is not a seed again: the seeds spread over
  // different consistent sets instead of restating the largest one.
  std::vector<char> taken(n, 0);
  std::vector<std::pair<int, int>> ranked;
  for (int seed : order) {
    if (static_cast<int>(poses.size()) >= options.seeds) break;
    if (degree[seed] < 2) break;  // sorted: no later one agrees with enough matches
    if (taken[seed]) continue;
    bits.common(seed, bits.members(seed), ranked);  // (shared agreeing matches, match)
    const size_t keep = std::min(ranked.size(), static_cast<size_t>(std::max(2, options.set_size)));
    // Most shared first, ties to the lower index: a total order, so the set is unique.
    const auto before = [](const auto& a, const auto& b) {
      return a.first > b.first || (a.first == b.first && a.second < b.second);
    };
    std::nth_element(ranked.begin(), ranked.begin() + keep, ranked.end(), before);
    std::sort(ranked.begin(), ranked.begin() + keep, before);
    std::vector<int> set{seed};
    for (size_t k = 0; k < keep; ++k) set.push_back(ranked[k].second);
    for (int k : set) taken[k] = 1;
    if (const auto T = weightedSvd(matches, set)) poses.push_back(*T);
  }
  return poses;
}

}  // namespace cmhanet
