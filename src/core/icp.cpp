#include "cmhanet/refinement/icp.hpp"

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/kdtree.hpp"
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
    const detail::Vector6d xi = detail::solveStep(eq);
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
