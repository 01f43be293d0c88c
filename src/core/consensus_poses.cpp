// Candidate poses from spatially consistent sets of matches (second-order spatial
// compatibility, after SC2-PCR: Chen et al., CVPR 2022). A rigid motion keeps
// distances, so two right matches agree on the length between their ends; a set of
// matches that pairwise agree, and share many agreeing matches, is spread over the
// whole overlap instead of one 16-point patch.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "cmhanet/estimators.hpp"

namespace cmhanet {
namespace {

// For each listed row j, how many bits it shares with row `seed` (matches agreeing
// with both): compiled twice, the popcnt instruction chosen at run time where the
// CPU has it (several times faster than the portable bit count).
__attribute__((target_clones("popcnt", "default"))) void sharedBits(const uint64_t* bits, int words, int seed,
                                                                    const std::vector<int>& rows,
                                                                    std::vector<std::pair<int, int>>& counts) {
  const uint64_t* a = bits + static_cast<size_t>(seed) * words;
  counts.resize(rows.size());
  for (size_t k = 0; k < rows.size(); ++k) {
    const uint64_t* b = bits + static_cast<size_t>(rows[k]) * words;
    int count = 0;
    for (int w = 0; w < words; ++w) count += __builtin_popcountll(a[w] & b[w]);
    counts[k] = {count, rows[k]};
  }
}

// Row i of the agreement bits: bit j is set when matches i and j (j != i) have
// end-to-end lengths within `threshold` of each other. Compiled twice, AVX2 chosen
// at run time; without FMA both give the same bits.
__attribute__((target_clones("avx2", "default"))) void agreementRow(
    int i, int n, float threshold, const float* __restrict sx, const float* __restrict sy, const float* __restrict sz,
    const float* __restrict tx, const float* __restrict ty, const float* __restrict tz, uint32_t* __restrict agree,
    uint64_t* __restrict row) {
  for (int j = 0; j < n; ++j) {
    const float dsx = sx[j] - sx[i], dsy = sy[j] - sy[i], dsz = sz[j] - sz[i];
    const float dtx = tx[j] - tx[i], dty = ty[j] - ty[i], dtz = tz[j] - tz[i];
    const float gap =
        std::abs(std::sqrt(dsx * dsx + dsy * dsy + dsz * dsz) - std::sqrt(dtx * dtx + dty * dty + dtz * dtz));
    agree[j] = gap < threshold;
  }
  agree[i] = 0;  // a match does not count as agreeing with itself
  for (int w = 0; w * 64 < n; ++w) {
    const int count = std::min(64, n - w * 64);
    const uint32_t* a = agree + w * 64;
    uint64_t word = 0;
    for (int b = 0; b < count; ++b) word |= static_cast<uint64_t>(a[b]) << b;
    row[w] = word;
  }
}

// One bit per match pair: row i's bit j is set when matches i and j agree on length.
class CompatibilityBits {
 public:
  CompatibilityBits(const Correspondences& matches, float threshold, int threads)
      : n_(static_cast<int>(matches.size())), words_((n_ + 63) / 64), bits_(static_cast<size_t>(n_) * words_, 0) {
    std::vector<float> sx(n_), sy(n_), sz(n_), tx(n_), ty(n_), tz(n_);
    for (int k = 0; k < n_; ++k) {
      sx[k] = matches[k].source.x(), sy[k] = matches[k].source.y(), sz[k] = matches[k].source.z();
      tx[k] = matches[k].target.x(), ty[k] = matches[k].target.y(), tz[k] = matches[k].target.z();
    }
    // Whole rows (each pair twice) so that threads never write the same word.
#pragma omp parallel num_threads(std::max(1, threads))
    {
      std::vector<uint32_t> agree(n_);
#pragma omp for schedule(static)
      for (int i = 0; i < n_; ++i)
        agreementRow(i, n_, threshold, sx.data(), sy.data(), sz.data(), tx.data(), ty.data(), tz.data(), agree.data(),
                     &bits_[static_cast<size_t>(i) * words_]);
    }
  }

  const uint64_t* row(int i) const { return &bits_[static_cast<size_t>(i) * words_]; }
  int degree(int i) const {
    int count = 0;
    for (int w = 0; w < words_; ++w) count += __builtin_popcountll(row(i)[w]);
    return count;
  }
  /// (matches agreeing with both i and j, j) for each listed j.
  void common(int i, const std::vector<int>& js, std::vector<std::pair<int, int>>& counts) const {
    sharedBits(bits_.data(), words_, i, js, counts);
  }
  std::vector<int> members(int i) const {
    std::vector<int> out;
    const uint64_t* r = row(i);
    for (int w = 0; w < words_; ++w)
      for (uint64_t word = r[w]; word; word &= word - 1) out.push_back(w * 64 + __builtin_ctzll(word));
    return out;
  }

 private:
  int n_, words_;
  std::vector<uint64_t> bits_;
};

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
