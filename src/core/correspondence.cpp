#include "cmhanet/features/correspondence.hpp"

#include <algorithm>

namespace cmhanet {
namespace {

constexpr int kBlock = 256;

// Squared residuals |R s + t - q|^2 of a block of matches, laid out so the compiler
// vectorises across matches. The sums are associated as Eigen's fixed-size product
// and squaredNorm associate them (a + (b + c)), so every residual is the one
// `(R * s + t - q).squaredNorm()` gives, bit for bit: no inlier set changes. Compiled
// twice, AVX2 chosen at run time; without FMA the two give the same values.
__attribute__((target_clones("avx2", "default"))) void squaredResiduals(const float* __restrict R,
                                                                        const float* __restrict t, int n,
                                                                        const float* __restrict s,
                                                                        const float* __restrict q,
                                                                        float* __restrict out) {
  for (int k = 0; k < n; ++k) {
    const float sx = s[k], sy = s[kBlock + k], sz = s[2 * kBlock + k];
    const float dx = R[0] * sx + (R[3] * sy + R[6] * sz) + t[0] - q[k];
    const float dy = R[1] * sx + (R[4] * sy + R[7] * sz) + t[1] - q[kBlock + k];
    const float dz = R[2] * sx + (R[5] * sy + R[8] * sz) + t[2] - q[2 * kBlock + k];
    out[k] = dx * dx + (dy * dy + dz * dz);
  }
}

}  // namespace

std::vector<int> inlierIndices(const Correspondences& correspondences, const Eigen::Matrix4d& T_target_source,
                               double threshold) {
  const Eigen::Matrix3f R = T_target_source.topLeftCorner<3, 3>().cast<float>();  // column-major
  const Eigen::Vector3f t = T_target_source.topRightCorner<3, 1>().cast<float>();
  const float t2 = static_cast<float>(threshold * threshold);
  std::vector<int> inliers;
  float s[3 * kBlock], q[3 * kBlock], residual[kBlock];
  const int n = static_cast<int>(correspondences.size());
  for (int start = 0; start < n; start += kBlock) {
    const int count = std::min(kBlock, n - start);
    for (int k = 0; k < count; ++k) {
      const auto& c = correspondences[start + k];
      for (int axis = 0; axis < 3; ++axis) {
        s[axis * kBlock + k] = c.source[axis];
        q[axis * kBlock + k] = c.target[axis];
      }
    }
    squaredResiduals(R.data(), t.data(), count, s, q, residual);
    for (int k = 0; k < count; ++k)
      if (residual[k] < t2) inliers.push_back(start + k);
  }
  return inliers;
}

}  // namespace cmhanet
