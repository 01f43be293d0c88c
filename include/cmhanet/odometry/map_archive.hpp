#pragma once
// A map on disk: its keyframes (colour JPEG and depth PNG with their cameras,
// appearance descriptor, pose in the map) and the pose graph's edges, in one
// directory with a map.yaml that names the format version and the model whose
// registrations made the closures. ROS-free.
//
//   map.yaml                 format_version, model_hash, keyframes, edges
//   keyframes/000042.png     depth, 16-bit millimetres
//   keyframes/000042.jpg     colour (absent when the frame had none)
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "cmhanet/features/appearance.hpp"
#include "cmhanet/io/compressed_frame.hpp"
#include "cmhanet/odometry/pose_graph.hpp"
#include "cmhanet/registration/registration.hpp"

namespace cmhanet::odometry {

struct SavedKeyframe {
  int id = -1;  ///< 0 .. keyframes - 1 in a saved map
  double stamp = 0.0;
  Eigen::Matrix4d T_map_keyframe = Eigen::Matrix4d::Identity();
  std::shared_ptr<const cmhanet::CompressedFrame> frame;
  cmhanet::AppearanceDescriptor appearance;
};

struct SavedMap {
  static constexpr int kFormatVersion = 1;
  /// fileHash() of the model the closures were verified with; "classical" without one.
  std::string model_hash;
  std::vector<SavedKeyframe> keyframes;
  std::vector<PoseGraphEdge> edges;  ///< between saved keyframe ids
};

/// What a map names its model by: the network's file hash, or "classical".
std::string modelHashOf(const cmhanet::Registrar& registrar);

/// Writes the map to `directory` (made if missing; an older map there is
/// replaced only once the new one is complete). Throws std::runtime_error.
void saveMap(const SavedMap& map, const std::string& directory);

/// Reads and checks a map: a map of another format version, or of another model
/// than `model_hash`, is refused, as is one whose files do not agree with it.
/// Throws cmhanet::InputError naming the field ("map_file.keyframes[3].pose").
SavedMap loadMap(const std::string& directory, const std::string& model_hash);

}  // namespace cmhanet::odometry
