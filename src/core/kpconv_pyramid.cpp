#include "cmhanet/kpconv_pyramid.hpp"

#include "cmhanet/errors.hpp"
#include "cmhanet/kdtree.hpp"
#include "cmhanet/voxel_grid.hpp"

namespace cmhanet {

NeighborIndices radiusNeighbors(const Points& queries, const Points& support, float radius, int limit) {
  if (limit < 1) throw InputError("neighbor_limit", "must be >= 1");
  const int pad = static_cast<int>(support.rows());
  NeighborIndices out = NeighborIndices::Constant(queries.rows(), limit, pad);
  if (support.rows() == 0) return out;
  const PointKdTree tree(support);
  std::vector<int> found;
  for (Eigen::Index q = 0; q < queries.rows(); ++q) {
    tree.radius(queries.row(q).data(), radius, found);
    const int n = std::min<int>(limit, static_cast<int>(found.size()));
    for (int k = 0; k < n; ++k) out(q, k) = found[k];
  }
  return out;
}

KpconvPyramid buildKpconvPyramid(const Points& points, const PyramidOptions& options) {
  if (points.rows() == 0) throw InputError("points", "cloud is empty");
  if (options.num_stages < 1) throw InputError("num_stages", "must be >= 1");
  if (static_cast<int>(options.neighbor_limits.size()) != options.num_stages)
    throw InputError("neighbor_limits", "need one limit per stage (" + std::to_string(options.num_stages) + "), got " +
                                            std::to_string(options.neighbor_limits.size()));
  if (!(options.voxel > 0.f)) throw InputError("voxel", "must be > 0");

  KpconvPyramid pyramid;
  float voxel = options.voxel;
  for (int s = 0; s < options.num_stages; ++s) {
    pyramid.points.push_back(s == 0 ? points : gridSubsample(pyramid.points.back(), voxel));
    voxel *= 2.f;
  }
  float radius = options.radius_factor * options.voxel;
  for (int s = 0; s < options.num_stages; ++s) {
    const auto& current = pyramid.points[s];
    pyramid.neighbors.push_back(radiusNeighbors(current, current, radius, options.neighbor_limits[s]));
    if (s + 1 < options.num_stages) {
      const auto& coarser = pyramid.points[s + 1];
      pyramid.subsampling.push_back(radiusNeighbors(coarser, current, radius, options.neighbor_limits[s]));
      pyramid.upsampling.push_back(radiusNeighbors(current, coarser, 2.f * radius, options.neighbor_limits[s + 1]));
    }
    radius *= 2.f;
  }
  return pyramid;
}

}  // namespace cmhanet
