#pragma once
// Where the tools find the shipped model when --model is not given.
#include <string>

namespace cmhanet::tools {

/// The model shipped with the package: beside an installed tool
/// (<prefix>/lib/cmhanet_ros/<tool> -> <prefix>/share/cmhanet_ros/models/cmhanet.pt)
/// when that file exists, else models/cmhanet.pt of the source tree the tool was
/// built from (devel space).
std::string shippedModelPath();

}  // namespace cmhanet::tools
