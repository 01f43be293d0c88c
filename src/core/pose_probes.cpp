#include "cmhanet/refinement/pose_probes.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace cmhanet {

std::vector<Eigen::Matrix4d> probeStarts(const Eigen::Matrix4d& T_target_source, const Eigen::Vector3d& centre,
                                         double degrees, double metres) {
  std::vector<Eigen::Matrix4d> starts;
  for (int axis = 0; axis < 3 && degrees != 0.0; ++axis)
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(sign * degrees * M_PI / 180.0, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
      Eigen::Matrix4d turn = Eigen::Matrix4d::Identity();
      turn.topLeftCorner<3, 3>() = R;
      turn.topRightCorner<3, 1>() = centre - R * centre;
      starts.push_back(turn * T_target_source);
    }
  for (int axis = 0; axis < 3 && metres != 0.0; ++axis)
    for (double sign : {-1.0, 1.0}) {
      Eigen::Matrix4d start = T_target_source;
      start.topRightCorner<3, 1>() += sign * metres * Eigen::Vector3d::Unit(axis);
      starts.push_back(start);
    }
  return starts;
}

}  // namespace cmhanet
