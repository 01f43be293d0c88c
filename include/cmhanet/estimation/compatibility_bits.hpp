#pragma once
// Which pairs of matches agree on their lengths: a rigid motion keeps distances,
// so two right matches have end-to-end lengths (source to source, target to
// target) that differ by less than the sensor noise. One bit per pair, the input
// of second-order spatial compatibility (SC2-PCR, consensusPoses).
#include <cstdint>
#include <utility>
#include <vector>

#include "cmhanet/features/correspondence.hpp"

namespace cmhanet {

class CompatibilityBits {
 public:
  /// Row i's bit j is set when matches i and j (j != i) have lengths differing by
  /// less than `threshold` metres. Each pair is tested once (a 64 x 64 block and
  /// its transpose); the same bits on any number of threads and with or without AVX2
  /// (allow_avx2 false: the portable kernel, whatever the CPU has).
  CompatibilityBits(const Correspondences& matches, float threshold, int threads = 1, bool allow_avx2 = true);

  int size() const { return n_; }
  const uint64_t* row(int i) const { return &bits_[static_cast<size_t>(i) * words_]; }
  bool agree(int i, int j) const { return (row(i)[j / 64] >> (j % 64)) & 1u; }
  /// How many matches agree with match i.
  int degree(int i) const;
  /// (how many matches agree with both i and j, j) for each listed j: the
  /// second-order count, the costliest part of consensusPoses. One thread: a
  /// parallel region per seed costs more than it saves.
  /// Why: doc/decisions/model-lgr-consensus.md
  void common(int i, const std::vector<int>& js, std::vector<std::pair<int, int>>& counts) const;
  /// The matches that agree with match i, in index order.
  std::vector<int> members(int i) const;

 private:
  int n_, words_;
  std::vector<uint64_t> bits_;
};

}  // namespace cmhanet
