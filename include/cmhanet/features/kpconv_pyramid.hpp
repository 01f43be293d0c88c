#pragma once
// Inputs of a KPConv-FPN encoder, built once per frame in C++ and shared with
// training (pybind11), so the network never sees inputs built differently at
// run time. Mirrors GeoTransformer's precompute_data_stack_mode.
#include <vector>

#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

using NeighborIndices = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct PyramidOptions {
  int num_stages = 4;
  float voxel = 0.025f;                              ///< stage-0 voxel; stage s uses voxel * 2^s
  float radius_factor = 2.5f;                        ///< neighbour radius = factor * voxel at each stage
  std::vector<int> neighbor_limits{38, 36, 36, 38};  ///< one per stage
  /// OpenMP threads of the neighbour searches. Given, not left to OpenMP: a thread
  /// started with std::thread (the node's global thread) has the process default,
  /// every core, whatever the thread that loaded the model set.
  int threads = 1;
};

/// One stage per level. Index lists are padded with the size of the support
/// set they index (KPConv's "shadow" point), closest neighbour first.
struct KpconvPyramid {
  std::vector<Points> points;                ///< stage s points
  std::vector<NeighborIndices> neighbors;    ///< s -> s, limit[s], padded with |points[s]|
  std::vector<NeighborIndices> subsampling;  ///< s+1 queries into s, limit[s], padded with |points[s]|
  std::vector<NeighborIndices>
      upsampling;  ///< s queries into s+1: the nearest within 2x radius (one column), else |points[s+1]|
};

/// `points` must already be voxelised at options.voxel (stage 0 is taken as is).
/// Throws InputError on empty input or a limits list of the wrong length.
KpconvPyramid buildKpconvPyramid(const Points& points, const PyramidOptions& options);

/// Radius neighbours of each query row in `support`, at most `limit`, closest
/// first, padded with support.rows().
NeighborIndices radiusNeighbors(const Points& queries, const Points& support, float radius, int limit);

}  // namespace cmhanet
