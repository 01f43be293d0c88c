#pragma once
// Point-to-plane ICP (Gauss-Newton on a linearised rotation), also the source
// of the registration covariance.
#include <Eigen/Core>

#include "cmhanet/geometry/kdtree.hpp"
#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet {

struct IcpOptions {
  double max_correspondence_distance = 0.05;  ///< metres
  int max_iterations = 30;
  /// A step smaller than both ends the pass. 1e-4 (0.1 mm, 0.006 deg): a tighter
  /// bound about doubles the iterations and moves the final pose by under a
  /// millimetre.
  double convergence_translation = 1e-4;  ///< metres per step
  double convergence_rotation = 1e-4;     ///< radians per step
  /// OpenMP threads of the nearest-neighbour searches (given: a std::thread has
  /// the process default, every core, not its creator's setting).
  int threads = 1;
};

struct IcpResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  /// 6x6 covariance of the pose in ROS order (x, y, z, roll, pitch, yaw):
  /// sigma^2 * (J^T J)^-1 of the point-to-plane normal equations at the solution.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  double fitness = 0.0;  ///< fraction of source points with a target within the distance
  double rmse = 0.0;     ///< of point-to-plane residuals over those pairs
  /// How well the matched geometry pins down all six degrees of freedom: the
  /// smallest over the largest eigenvalue of J^T J at the solution, with rotations
  /// taken about the matched points' centroid and scaled by their RMS radius (so
  /// the number is unitless). About 0.1-0.3 for a room corner; near 0 when a
  /// plane or a corridor lets the pose slide in some direction.
  double conditioning = 0.0;
  int correspondences = 0;
  int iterations = 0;
  bool converged = false;
};

/// Needs target normals. Throws InputError when the target has none or a
/// cloud is empty.
IcpResult pointToPlaneIcp(const Points& source, const PointCloud& target, const Eigen::Matrix4d& initial,
                          const IcpOptions& options = {});
/// Same with the target's k-d tree built by the caller (over target.points), for
/// several passes against one target.
IcpResult pointToPlaneIcp(const Points& source, const PointCloud& target, const PointKdTree& target_tree,
                          const Eigen::Matrix4d& initial, const IcpOptions& options = {});

}  // namespace cmhanet
