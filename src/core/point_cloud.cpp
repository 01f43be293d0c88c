#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

Points transformPoints(const Points& points, const Eigen::Matrix4d& T) {
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::RowVector3f t = T.topRightCorner<3, 1>().cast<float>().transpose();
  return (points * R.transpose()).rowwise() + t;
}

Points rotateVectors(const Points& vectors, const Eigen::Matrix4d& T) {
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  return vectors * R.transpose();
}

PointCloud selectRows(const PointCloud& cloud, const std::vector<int>& indices) {
  PointCloud out;
  const auto n = static_cast<Eigen::Index>(indices.size());
  out.points.resize(n, 3);
  if (cloud.hasColors()) out.colors.resize(n, 3);
  if (cloud.hasNormals()) out.normals.resize(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    const int i = indices[k];
    out.points.row(k) = cloud.points.row(i);
    if (cloud.hasColors()) out.colors.row(k) = cloud.colors.row(i);
    if (cloud.hasNormals()) out.normals.row(k) = cloud.normals.row(i);
  }
  return out;
}

}  // namespace cmhanet
