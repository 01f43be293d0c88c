#include "cmhanet/visibility.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace cmhanet {

namespace {

constexpr double kMinDepth = 0.1;  // metres: nothing nearer is judged

// Unsigned: shifting a negative cell index is undefined behaviour.
uint64_t cellKey(long long u, long long v) {
  return (static_cast<uint64_t>(u) << 32) ^ (static_cast<uint64_t>(v) & 0xffffffffULL);
}

}  // namespace

double freeSpaceViolation(const Points& source, const Points& target, const Eigen::Matrix4d& T_target_source,
                          const FreeSpaceOptions& options) {
  // The nearest target surface seen along each ray cell.
  std::unordered_map<uint64_t, float> nearest;
  nearest.reserve(static_cast<size_t>(target.rows()) * 4);
  for (Eigen::Index i = 0; i < target.rows(); ++i) {
    const float z = target(i, 2);
    if (!(z > kMinDepth)) continue;
    const long long u = std::llround(target(i, 0) / z / options.cell),
                    v = std::llround(target(i, 1) / z / options.cell);
    for (long long du = -1; du <= 1; ++du) {
      for (long long dv = -1; dv <= 1; ++dv) {
        auto [it, inserted] = nearest.try_emplace(cellKey(u + du, v + dv), z);
        if (!inserted && z < it->second) it->second = z;
      }
    }
  }
  const Eigen::Matrix3f R = T_target_source.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T_target_source.topRightCorner<3, 1>().cast<float>();
  long judged = 0, violations = 0;
  for (Eigen::Index i = 0; i < source.rows(); ++i) {
    const Eigen::Vector3f p = R * source.row(i).transpose() + t;
    if (!(p.z() > kMinDepth)) continue;
    const auto it =
        nearest.find(cellKey(std::llround(p.x() / p.z() / options.cell), std::llround(p.y() / p.z() / options.cell)));
    if (it == nearest.end()) continue;
    ++judged;
    violations += p.z() < it->second - options.margin - options.margin_per_m * it->second;
  }
  return judged == 0 ? 0.0 : static_cast<double>(violations) / static_cast<double>(judged);
}

}  // namespace cmhanet
