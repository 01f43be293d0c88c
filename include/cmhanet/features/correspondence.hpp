#pragma once
#include <Eigen/Core>
#include <vector>

namespace cmhanet {

/// A putative match between a source point and a target point.
struct Correspondence {
  Eigen::Vector3f source;
  Eigen::Vector3f target;
  float weight = 1.0f;  ///< confidence; estimators weight by it
  int group = 0;        ///< superpoint pair (LGR groups), 0 when ungrouped
  /// Both ends lie on their frame's dominant plane (a floor matched to the floor):
  /// many wrong poses explain such a match as well as the right one (LgrOptions::plane_vote).
  bool on_planes = false;
  int source_index = -1;
  int target_index = -1;
};

using Correspondences = std::vector<Correspondence>;

/// Indices of the correspondences within `threshold` metres after T_target_source.
std::vector<int> inlierIndices(const Correspondences& correspondences, const Eigen::Matrix4d& T_target_source,
                               double threshold);

}  // namespace cmhanet
