#pragma once
// Voxel-grid subsampling: one centroid per occupied voxel. This is also the
// grid subsampling step of the KPConv pyramid, so it must stay deterministic
// (voxels are emitted in the order their first point appears).
#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

/// Averages points, colours and normals (renormalised) per voxel of edge `voxel`.
PointCloud voxelDownsample(const PointCloud& cloud, float voxel);

/// Points-only variant used by the pyramid builder.
Points gridSubsample(const Points& points, float voxel);

}  // namespace cmhanet
