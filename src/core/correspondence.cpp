#include "cmhanet/correspondence.hpp"

namespace cmhanet {

std::vector<int> inlierIndices(const Correspondences& correspondences, const Eigen::Matrix4d& T_target_source,
                               double threshold) {
  const Eigen::Matrix3f R = T_target_source.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T_target_source.topRightCorner<3, 1>().cast<float>();
  const float t2 = static_cast<float>(threshold * threshold);
  std::vector<int> inliers;
  for (size_t k = 0; k < correspondences.size(); ++k) {
    const auto& c = correspondences[k];
    if ((R * c.source + t - c.target).squaredNorm() < t2) inliers.push_back(static_cast<int>(k));
  }
  return inliers;
}

}  // namespace cmhanet
