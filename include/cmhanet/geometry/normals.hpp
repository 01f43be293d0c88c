#pragma once
#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

/// Surface normals from the neighbours within `radius` (PCL, OpenMP), flipped
/// towards `viewpoint` (the camera origin for camera-frame clouds). Points with
/// too few neighbours get the viewing direction as normal, so no NaN escapes.
Points estimateNormals(const Points& points, float radius, const Eigen::Vector3f& viewpoint = Eigen::Vector3f::Zero(),
                       int threads = 2);

}  // namespace cmhanet
