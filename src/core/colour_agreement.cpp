#include "cmhanet/features/colour_agreement.hpp"

#include <cmath>

namespace cmhanet {

namespace {

// ITU-R BT.601 luma: the grey level a camera's own conversion would give.
double grey(const Colors& colors, Eigen::Index i) {
  return 0.299 * colors(i, 0) + 0.587 * colors(i, 1) + 0.114 * colors(i, 2);
}

}  // namespace

ColourAgreement colourAgreement(const PointCloud& source, const PointCloud& target, const PointKdTree& target_tree,
                                const Eigen::Matrix4d& T_target_source, double radius, long min_pairs) {
  ColourAgreement out;
  if (!source.hasColors() || !target.hasColors()) return out;
  const Eigen::Matrix3f R = T_target_source.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T_target_source.topRightCorner<3, 1>().cast<float>();
  const float r2 = static_cast<float>(radius * radius);
  // One pass of sums: mean and covariance of the paired grey levels.
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (Eigen::Index i = 0; i < source.size(); ++i) {
    const Eigen::Vector3f p = R * source.points.row(i).transpose() + t;
    float d2 = 0.f;
    const int j = target_tree.nearestWithin(p.data(), r2, d2);
    if (j < 0) continue;
    const double a = grey(source.colors, i), b = grey(target.colors, j);
    sa += a;
    sb += b;
    saa += a * a;
    sbb += b * b;
    sab += a * b;
    ++out.pairs;
  }
  if (out.pairs < min_pairs) return out;
  const double n = static_cast<double>(out.pairs);
  const double var_a = saa / n - (sa / n) * (sa / n), var_b = sbb / n - (sb / n) * (sb / n);
  constexpr double kNoContrast = 1e-6;  // grey variance of a uniform surface, ~0.1 % of the range
  if (var_a < kNoContrast || var_b < kNoContrast) return out;
  out.judged = true;
  out.correlation = (sab / n - (sa / n) * (sb / n)) / std::sqrt(var_a * var_b);
  return out;
}

}  // namespace cmhanet
