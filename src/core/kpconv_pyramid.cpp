#include "cmhanet/features/kpconv_pyramid.hpp"

#include <memory>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/kdtree.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"

namespace cmhanet {

namespace {

NeighborIndices radiusNeighbors(const Points& queries, const PointKdTree& support, float radius, int limit,
                                int threads) {
  if (limit < 1) throw InputError("neighbor_limit", "must be >= 1");
  const int pad = static_cast<int>(support.size());
  NeighborIndices out = NeighborIndices::Constant(queries.rows(), limit, pad);
  if (support.size() == 0) return out;
#pragma omp parallel num_threads(threads)
  {
    // Queries are independent and write their own row: the same result on any
    // number of threads.
    std::vector<int> found;
#pragma omp for schedule(static)
    for (Eigen::Index q = 0; q < queries.rows(); ++q) {
      support.radius(queries.row(q).data(), radius, found);
      const int n = std::min<int>(limit, static_cast<int>(found.size()));
      for (int k = 0; k < n; ++k) out(q, k) = found[k];
    }
  }
  return out;
}

/// Nearest support point within `radius`, else the padding index: one column.
NeighborIndices nearestWithin(const Points& queries, const PointKdTree& support, float radius, int threads) {
  const int pad = static_cast<int>(support.size());
  NeighborIndices out = NeighborIndices::Constant(queries.rows(), 1, pad);
  if (support.size() == 0) return out;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (Eigen::Index q = 0; q < queries.rows(); ++q) {
    float sq = 0.f;
    const int idx = support.nearest(queries.row(q).data(), sq);
    if (idx >= 0 && sq <= radius * radius) out(q, 0) = idx;
  }
  return out;
}

}  // namespace

NeighborIndices radiusNeighbors(const Points& queries, const Points& support, float radius, int limit) {
  if (limit < 1) throw InputError("neighbor_limit", "must be >= 1");
  if (support.rows() == 0) return NeighborIndices::Constant(queries.rows(), limit, 0);
  return radiusNeighbors(queries, PointKdTree(support), radius, limit, 1);
}

KpconvPyramid buildKpconvPyramid(const Points& points, const PyramidOptions& options) {
  if (points.rows() == 0) throw InputError("points", "cloud is empty");
  if (options.num_stages < 1) throw InputError("num_stages", "must be >= 1");
  if (static_cast<int>(options.neighbor_limits.size()) != options.num_stages)
    throw InputError("neighbor_limits", "need one limit per stage (" + std::to_string(options.num_stages) + "), got " +
                                            std::to_string(options.neighbor_limits.size()));
  if (!(options.voxel > 0.f)) throw InputError("voxel", "must be > 0");
  if (options.threads < 1) throw InputError("threads", "must be >= 1");
  const int threads = options.threads;

  KpconvPyramid pyramid;
  float voxel = options.voxel;
  for (int s = 0; s < options.num_stages; ++s) {
    pyramid.points.push_back(s == 0 ? points : gridSubsample(pyramid.points.back(), voxel));
    voxel *= 2.f;
  }
  // One tree per stage, shared by the searches that use the stage as support.
  std::vector<std::unique_ptr<PointKdTree>> trees;
  for (const auto& stage : pyramid.points) trees.push_back(std::make_unique<PointKdTree>(stage));
  float radius = options.radius_factor * options.voxel;
  for (int s = 0; s < options.num_stages; ++s) {
    const auto& current = pyramid.points[s];
    pyramid.neighbors.push_back(radiusNeighbors(current, *trees[s], radius, options.neighbor_limits[s], threads));
    if (s + 1 < options.num_stages) {
      const auto& coarser = pyramid.points[s + 1];
      pyramid.subsampling.push_back(radiusNeighbors(coarser, *trees[s], radius, options.neighbor_limits[s], threads));
      pyramid.upsampling.push_back(nearestWithin(current, *trees[s + 1], 2.f * radius, threads));
    }
    radius *= 2.f;
  }
  return pyramid;
}

}  // namespace cmhanet
