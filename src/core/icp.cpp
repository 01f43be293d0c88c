#include "cmhanet/icp.hpp"

#include "cmhanet/errors.hpp"
#include "cmhanet/kdtree.hpp"
#include "point_to_plane.hpp"

namespace cmhanet {

namespace {

using detail::NormalEquations;

// Point-to-plane normal equations about the current pose: r = n . (p - q),
// J = [ (p x n)^T, n^T ] for a left-multiplied small motion (omega, tau).
NormalEquations linearise(const Points& source, const PointCloud& target, const PointKdTree& tree,
                          const Eigen::Matrix4d& T, float max_sq, int threads) {
  const Points moved = transformPoints(source, T);
  std::vector<int> match(moved.rows(), -1);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    float d2 = 0.f;
    match[i] = tree.nearestWithin(moved.row(i).data(), max_sq, d2);
  }
  NormalEquations eq;
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    if (match[i] < 0) continue;
    eq.add(moved.row(i).transpose().cast<double>(), target.points.row(match[i]).transpose().cast<double>(),
           target.normals.row(match[i]).transpose().cast<double>());
  }
  return eq;
}

// Point-to-point rows of the anchors within `radius` at T: r = p - q per axis,
// J = [(p x e)^T, e^T], Cauchy-weighted so that a wrong match pulls little.
NormalEquations anchorEquations(const Correspondences& anchors, const Eigen::Matrix4d& T, double radius) {
  NormalEquations eq;
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T.topRightCorner<3, 1>();
  const double scale_sq = 0.25 * radius * radius;
  for (const auto& c : anchors) {
    const Eigen::Vector3d p = R * c.source.cast<double>() + t;
    const Eigen::Vector3d d = p - c.target.cast<double>();
    const double d2 = d.squaredNorm();
    if (d2 > radius * radius) continue;
    const double w = c.weight / (1.0 + d2 / scale_sq);
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(axis);
      detail::Vector6d J;
      J << p.cross(e), e;
      eq.addRow(J, d(axis), w);
    }
  }
  return eq;
}

// The Gauss-Newton step of the geometric pairs, plus the anchors at their share.
detail::Vector6d step(const NormalEquations& geometric, const Eigen::Matrix4d& T, const IcpOptions& options) {
  if (!options.anchors || !(options.anchor_weight > 0.0))
    return detail::solveWellConditionedStep(geometric, options.degeneracy_ratio);
  const NormalEquations anchors = anchorEquations(*options.anchors, T, options.anchor_radius);
  if (anchors.count == 0) return detail::solveWellConditionedStep(geometric, options.degeneracy_ratio);
  // Per-pair averages mixed at anchor_weight : 1, as (1 - w) geometric + w anchors.
  const double per_pair = options.anchor_weight * geometric.count / anchors.count;
  return detail::solveStep(geometric, anchors, per_pair / (1.0 + per_pair));
}

}  // namespace

IcpResult pointToPlaneIcp(const Points& source, const PointCloud& target, const Eigen::Matrix4d& initial,
                          const IcpOptions& options) {
  if (target.empty()) throw InputError("target", "cloud is empty");
  return pointToPlaneIcp(source, target, PointKdTree(target.points), initial, options);
}

IcpResult pointToPlaneIcp(const Points& source, const PointCloud& target, const PointKdTree& tree,
                          const Eigen::Matrix4d& initial, const IcpOptions& options) {
  if (source.rows() == 0) throw InputError("source", "cloud is empty");
  if (target.empty()) throw InputError("target", "cloud is empty");
  if (!target.hasNormals()) throw InputError("target.normals", "point-to-plane ICP needs target normals");
  const float max_sq = static_cast<float>(options.max_correspondence_distance * options.max_correspondence_distance);

  IcpResult result;
  result.T_target_source = initial;
  NormalEquations eq;
  for (int it = 0; it < options.max_iterations; ++it) {
    eq = linearise(source, target, tree, result.T_target_source, max_sq, options.threads);
    result.iterations = it + 1;
    if (eq.count < 6) break;
    const detail::Vector6d xi = step(eq, result.T_target_source, options);
    if (!xi.allFinite()) break;
    result.T_target_source = detail::exponential(xi) * result.T_target_source;
    if (xi.head<3>().norm() < options.convergence_rotation && xi.tail<3>().norm() < options.convergence_translation) {
      result.converged = true;
      break;
    }
  }
  // Statistics and covariance at the final pose.
  eq = linearise(source, target, tree, result.T_target_source, max_sq, options.threads);
  result.correspondences = eq.count;
  result.fitness = static_cast<double>(eq.count) / static_cast<double>(source.rows());
  if (eq.count > 6) {
    result.rmse = std::sqrt(eq.sum_sq / eq.count);
    result.conditioning = detail::conditioning(eq);
    result.covariance = detail::covariance(eq);
  } else {
    result.converged = false;
  }
  return result;
}

}  // namespace cmhanet
