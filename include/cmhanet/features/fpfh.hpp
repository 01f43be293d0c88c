#pragma once
// FPFH descriptors (PCL) and descriptor matching: the classical front end.
#include <Eigen/Core>

#include "cmhanet/features/correspondence.hpp"
#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

using Descriptors = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// 33-bin FPFH per point over neighbours within `radius`. Needs normals.
Descriptors computeFpfh(const PointCloud& cloud, float radius, int threads = 2);

/// Nearest-neighbour matches in descriptor space. With `mutual`, a pair is kept
/// only when each is the other's nearest; when that leaves fewer than
/// `min_mutual` pairs, the one-way matches from source to target are used.
Correspondences matchDescriptors(const PointCloud& source, const Descriptors& source_desc, const PointCloud& target,
                                 const Descriptors& target_desc, bool mutual = true, int min_mutual = 30);

}  // namespace cmhanet
