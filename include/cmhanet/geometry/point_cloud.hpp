#pragma once
// The point container shared by every stage of the core (and, later, by the
// training code through pybind11): row-major N x 3 float matrices map 1:1 onto
// numpy arrays without a copy.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cmhanet {

using Points = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Colors = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;  // RGB in [0, 1]

/// Points in one camera (or fragment) frame, metres. `colors` and `normals`
/// are either empty or have one row per point.
struct PointCloud {
  Points points;
  Colors colors;
  Points normals;

  Eigen::Index size() const { return points.rows(); }
  bool empty() const { return points.rows() == 0; }
  bool hasColors() const { return colors.rows() == points.rows() && !empty(); }
  bool hasNormals() const { return normals.rows() == points.rows() && !empty(); }
};

/// Applies a rigid transform to every row.
Points transformPoints(const Points& points, const Eigen::Matrix4d& T);

/// Rotates every row (for normals).
Points rotateVectors(const Points& vectors, const Eigen::Matrix4d& T);

/// Keeps the rows whose index is listed, in that order (points, colours, normals).
PointCloud selectRows(const PointCloud& cloud, const std::vector<int>& indices);

}  // namespace cmhanet
