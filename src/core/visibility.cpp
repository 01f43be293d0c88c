#include "cmhanet/geometry/visibility.hpp"

#include <cmath>
#include <cstdint>

namespace cmhanet {

namespace {

constexpr double kMinDepth = 0.1;  // metres: nothing nearer is judged

// Unsigned: shifting a negative cell index is undefined behaviour.
uint64_t cellKey(long long u, long long v) {
  return (static_cast<uint64_t>(u) << 32) ^ (static_cast<uint64_t>(v) & 0xffffffffULL);
}

}  // namespace

FreeSpaceGrid::FreeSpaceGrid(const Points& seen, const FreeSpaceOptions& options) : options_(options) {
  nearest_.reserve(static_cast<size_t>(seen.rows()) * 4);
  for (Eigen::Index i = 0; i < seen.rows(); ++i) {
    const float z = seen(i, 2);
    if (!(z > kMinDepth)) continue;
    const long long u = std::llround(seen(i, 0) / z / options_.cell), v = std::llround(seen(i, 1) / z / options_.cell);
    for (long long du = -1; du <= 1; ++du) {
      for (long long dv = -1; dv <= 1; ++dv) {
        auto [it, inserted] = nearest_.try_emplace(cellKey(u + du, v + dv), z);
        if (!inserted && z < it->second) it->second = z;
      }
    }
  }
}

FreeSpaceGrid::Verdict FreeSpaceGrid::judge(const Eigen::Vector3f& p) const {
  if (!(p.z() > kMinDepth)) return Verdict::Unjudged;
  const auto it =
      nearest_.find(cellKey(std::llround(p.x() / p.z() / options_.cell), std::llround(p.y() / p.z() / options_.cell)));
  if (it == nearest_.end()) return Verdict::Unjudged;
  return p.z() < it->second - options_.margin - options_.margin_per_m * it->second ? Verdict::InFront : Verdict::Behind;
}

double freeSpaceViolation(const Points& source, const Points& target, const Eigen::Matrix4d& T_target_source,
                          const FreeSpaceOptions& options) {
  const FreeSpaceGrid seen(target, options);
  const Eigen::Matrix3f R = T_target_source.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T_target_source.topRightCorner<3, 1>().cast<float>();
  long judged = 0, violations = 0;
  for (Eigen::Index i = 0; i < source.rows(); ++i) {
    const auto verdict = seen.judge(R * source.row(i).transpose() + t);
    if (verdict == FreeSpaceGrid::Verdict::Unjudged) continue;
    ++judged;
    violations += verdict == FreeSpaceGrid::Verdict::InFront;
  }
  return judged == 0 ? 0.0 : static_cast<double>(violations) / static_cast<double>(judged);
}

}  // namespace cmhanet
