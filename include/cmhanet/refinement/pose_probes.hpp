#pragma once
// Starting poses for the uniqueness check (RegistrationOptions::uniqueness):
// an accepted pose turned and moved a fixed step each way, so that ICP started
// from each can show whether the frames hold a second pose that fits as well.
#include <Eigen/Core>
#include <vector>

namespace cmhanet {

/// `T_target_source` turned by +-`degrees` about each axis of the target frame
/// through `centre` (target coordinates: turning about the camera would swing far
/// points metres away), then, separately, moved by +-`metres` along each axis:
/// 12 poses, in that order. An angle or distance of 0 leaves those six out.
std::vector<Eigen::Matrix4d> probeStarts(const Eigen::Matrix4d& T_target_source, const Eigen::Vector3d& centre,
                                         double degrees, double metres);

}  // namespace cmhanet
