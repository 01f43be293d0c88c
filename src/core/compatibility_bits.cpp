#include "cmhanet/estimation/compatibility_bits.hpp"

#include <immintrin.h>

#include <algorithm>

namespace cmhanet {
namespace {

// The matches' ends as six arrays, zero-padded to whole 64-column blocks.
struct Ends {
  std::vector<float> sx, sy, sz, tx, ty, tz;
};

// Whether lengths a = sqrt(A) and b = sqrt(B) differ by less than t, without a
// root: (a - b)^2 < t^2 <=> s = A + B - t^2 < 2ab <=> s < 0 or s^2 < 4AB (two
// roots would be the costly part of the test). Both kernels below do these operations
// in this order, without fused multiply-adds, so they give the same bits.
inline bool lengthsAgree(float A, float B, float t2) {
  const float s = (A + B) - t2;
  return s < 0.0f || s * s < (A * B) * 4.0f;
}

uint64_t agreementWordPortable(const Ends& e, int i, int j0, float t2) {
  uint64_t word = 0;
  for (int b = 0; b < 64; ++b) {
    const int j = j0 + b;
    const float dsx = e.sx[j] - e.sx[i], dsy = e.sy[j] - e.sy[i], dsz = e.sz[j] - e.sz[i];
    const float dtx = e.tx[j] - e.tx[i], dty = e.ty[j] - e.ty[i], dtz = e.tz[j] - e.tz[i];
    const float A = dsx * dsx + dsy * dsy + dsz * dsz, B = dtx * dtx + dty * dty + dtz * dtz;
    word |= static_cast<uint64_t>(lengthsAgree(A, B, t2)) << b;
  }
  return word;
}

__attribute__((target("avx2"))) inline __m256 squaredNorm(__m256 x, __m256 y, __m256 z) {
  return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)), _mm256_mul_ps(z, z));
}

__attribute__((target("avx2"))) uint64_t agreementWordAvx2(const Ends& e, int i, int j0, float t2) {
  const __m256 six = _mm256_set1_ps(e.sx[i]), siy = _mm256_set1_ps(e.sy[i]), siz = _mm256_set1_ps(e.sz[i]);
  const __m256 tix = _mm256_set1_ps(e.tx[i]), tiy = _mm256_set1_ps(e.ty[i]), tiz = _mm256_set1_ps(e.tz[i]);
  const __m256 vt2 = _mm256_set1_ps(t2), four = _mm256_set1_ps(4.0f), zero = _mm256_setzero_ps();
  uint64_t word = 0;
  for (int b = 0; b < 64; b += 8) {
    const int j = j0 + b;
    const __m256 A =
        squaredNorm(_mm256_sub_ps(_mm256_loadu_ps(&e.sx[j]), six), _mm256_sub_ps(_mm256_loadu_ps(&e.sy[j]), siy),
                    _mm256_sub_ps(_mm256_loadu_ps(&e.sz[j]), siz));
    const __m256 B =
        squaredNorm(_mm256_sub_ps(_mm256_loadu_ps(&e.tx[j]), tix), _mm256_sub_ps(_mm256_loadu_ps(&e.ty[j]), tiy),
                    _mm256_sub_ps(_mm256_loadu_ps(&e.tz[j]), tiz));
    const __m256 s = _mm256_sub_ps(_mm256_add_ps(A, B), vt2);
    const __m256 yes =
        _mm256_or_ps(_mm256_cmp_ps(s, zero, _CMP_LT_OQ),
                     _mm256_cmp_ps(_mm256_mul_ps(s, s), _mm256_mul_ps(_mm256_mul_ps(A, B), four), _CMP_LT_OQ));
    word |= static_cast<uint64_t>(static_cast<unsigned>(_mm256_movemask_ps(yes))) << b;
  }
  return word;
}

// In place: bit c of row r becomes bit r of row c (Hacker's Delight, 7-3, for
// least significant bit first).
void transpose64(uint64_t a[64]) {
  uint64_t m = 0x00000000FFFFFFFFull;
  for (int j = 32; j != 0; j >>= 1, m ^= m << j) {
    for (int k = 0; k < 64; k = ((k | j) + 1) & ~j) {
      const uint64_t t = ((a[k] >> j) ^ a[k | j]) & m;
      a[k] ^= t << j;
      a[k | j] ^= t;
    }
  }
}

// For each listed row: how many bits it shares with row `seed`. The popcnt
// instruction where the CPU has it (several times faster than the portable bit
// count), chosen at run time.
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

}  // namespace

CompatibilityBits::CompatibilityBits(const Correspondences& matches, float threshold, int threads, bool allow_avx2)
    : n_(static_cast<int>(matches.size())), words_((n_ + 63) / 64), bits_(static_cast<size_t>(n_) * words_, 0) {
  const size_t padded = static_cast<size_t>(words_) * 64;
  Ends e{std::vector<float>(padded), std::vector<float>(padded), std::vector<float>(padded),
         std::vector<float>(padded), std::vector<float>(padded), std::vector<float>(padded)};
  for (int k = 0; k < n_; ++k) {
    e.sx[k] = matches[k].source.x(), e.sy[k] = matches[k].source.y(), e.sz[k] = matches[k].source.z();
    e.tx[k] = matches[k].target.x(), e.ty[k] = matches[k].target.y(), e.tz[k] = matches[k].target.z();
  }
  const float t2 = threshold * threshold;
  const auto word = allow_avx2 && __builtin_cpu_supports("avx2") ? agreementWordAvx2 : agreementWordPortable;
  // Block row I computes blocks (I, J >= I) and writes the transpose of each into
  // (J, I): every word has one writer, whatever the threads.
#pragma omp parallel for num_threads(std::max(1, threads)) schedule(dynamic)
  for (int I = 0; I < words_; ++I) {
    uint64_t block[64];
    const int rows = std::min(64, n_ - I * 64);
    for (int J = I; J < words_; ++J) {
      const int columns = std::min(64, n_ - J * 64);
      const uint64_t valid = columns == 64 ? ~0ull : (1ull << columns) - 1;
      for (int r = 0; r < 64; ++r) block[r] = r < rows ? word(e, I * 64 + r, J * 64, t2) & valid : 0;
      if (J == I) {
        for (int r = 0; r < rows; ++r) bits_[static_cast<size_t>(I * 64 + r) * words_ + I] = block[r] & ~(1ull << r);
        continue;
      }
      for (int r = 0; r < rows; ++r) bits_[static_cast<size_t>(I * 64 + r) * words_ + J] = block[r];
      transpose64(block);
      for (int c = 0; c < columns; ++c) bits_[static_cast<size_t>(J * 64 + c) * words_ + I] = block[c];
    }
  }
}

int CompatibilityBits::degree(int i) const {
  int count = 0;
  for (int w = 0; w < words_; ++w) count += __builtin_popcountll(row(i)[w]);
  return count;
}

void CompatibilityBits::common(int i, const std::vector<int>& js, std::vector<std::pair<int, int>>& counts) const {
  sharedBits(bits_.data(), words_, i, js, counts);
}

std::vector<int> CompatibilityBits::members(int i) const {
  std::vector<int> out;
  const uint64_t* r = row(i);
  for (int w = 0; w < words_; ++w)
    for (uint64_t bits = r[w]; bits; bits &= bits - 1) out.push_back(w * 64 + __builtin_ctzll(bits));
  return out;
}

}  // namespace cmhanet
