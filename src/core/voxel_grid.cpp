#include "cmhanet/geometry/voxel_grid.hpp"

#include <cmath>
#include <unordered_map>

#include "cmhanet/core/errors.hpp"

namespace cmhanet {

namespace {

// 21 bits per axis: +-1M voxels, i.e. +-26 km at 2.5 cm, enough for any frame or fragment.
uint64_t voxelKey(const Eigen::Vector3f& p, float inv_voxel) {
  auto axis = [&](float x) { return static_cast<uint64_t>(std::floor(x * inv_voxel) + (1 << 20)) & 0x1FFFFF; };
  return axis(p.x()) | (axis(p.y()) << 21) | (axis(p.z()) << 42);
}

// Voxel id of every point, voxels numbered in order of first appearance.
std::vector<int> assignVoxels(const Points& points, float voxel, int& num_voxels) {
  if (!(voxel > 0.f)) throw InputError("voxel", "must be > 0");
  const float inv = 1.0f / voxel;
  std::unordered_map<uint64_t, int> ids;
  ids.reserve(points.rows() / 4 + 16);
  std::vector<int> assignment(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    auto [it, inserted] = ids.try_emplace(voxelKey(points.row(i).transpose(), inv), static_cast<int>(ids.size()));
    assignment[i] = it->second;
  }
  num_voxels = static_cast<int>(ids.size());
  return assignment;
}

// Per-voxel mean of `values` (rows of width 3).
Points averagePerVoxel(const Points& values, const std::vector<int>& assignment, int num_voxels,
                       const std::vector<int>& counts) {
  Points sums = Points::Zero(num_voxels, 3);
  for (Eigen::Index i = 0; i < values.rows(); ++i) sums.row(assignment[i]) += values.row(i);
  for (int v = 0; v < num_voxels; ++v) sums.row(v) /= static_cast<float>(counts[v]);
  return sums;
}

}  // namespace

PointCloud voxelDownsample(const PointCloud& cloud, float voxel) {
  int num_voxels = 0;
  const auto assignment = assignVoxels(cloud.points, voxel, num_voxels);
  std::vector<int> counts(num_voxels, 0);
  for (int v : assignment) ++counts[v];
  PointCloud out;
  out.points = averagePerVoxel(cloud.points, assignment, num_voxels, counts);
  if (cloud.hasColors()) out.colors = averagePerVoxel(cloud.colors, assignment, num_voxels, counts);
  if (cloud.hasNormals()) {
    out.normals = averagePerVoxel(cloud.normals, assignment, num_voxels, counts);
    out.normals.rowwise().normalize();
  }
  return out;
}

Points gridSubsample(const Points& points, float voxel) {
  PointCloud cloud;
  cloud.points = points;
  return voxelDownsample(cloud, voxel).points;
}

}  // namespace cmhanet
