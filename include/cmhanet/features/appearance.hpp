#pragma once
// A whole-frame appearance descriptor for finding where a frame may be in a map
// with no pose to go by: the frame shrunk to 40 x 30 grey pixels, blurred, zero
// mean and unit norm, compared by correlation (PTAM's relocaliser, Klein and
// Murray 2008). A few microseconds a comparison, so every keyframe of a map is
// ranked; only the best few are registered.
#include <Eigen/Core>

#include "cmhanet/geometry/rgbd_frame.hpp"

namespace cmhanet {

using AppearanceDescriptor = Eigen::VectorXf;

/// From the colour image, or the depth image when the frame has no colour. An
/// empty descriptor when the image is blank (no contrast).
AppearanceDescriptor describeAppearance(const RgbdFrame& frame);

/// Normalised cross-correlation in [-1, 1]; -1 when either descriptor is empty or they differ in size.
double appearanceSimilarity(const AppearanceDescriptor& a, const AppearanceDescriptor& b);

}  // namespace cmhanet
