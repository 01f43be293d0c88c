#pragma once
// What the tools register: frames of an RGB-D dataset (7-Scenes, TUM) or
// 3DMatch fragments, addressed by the number in their file names.
#include <memory>
#include <optional>
#include <string>

#include "cmhanet/io/datasets.hpp"
#include "cmhanet/registration/registration.hpp"

namespace cmhanet::tools {

class FrameSource {
 public:
  /// A folder with cloud_bin_*.npy/.ply is read as fragments, else as RGB-D frames.
  static std::unique_ptr<FrameSource> open(const std::string& directory, const DepthOptions& depth);
  virtual ~FrameSource() = default;

  /// Loads frame `number` (I/O, not timed by the tools).
  virtual void load(int number) = 0;
  /// Prepares the loaded frame `number` (what a pair's time includes).
  virtual PreparedFrame prepare(int number, const Registrar& registrar) const = 0;
  /// Points of frame `number` in metres (for overlap), in its own frame.
  virtual Points points(int number) const = 0;
  /// Ground-truth pose (camera to world), when the dataset has one.
  virtual std::optional<Eigen::Matrix4d> pose(int number) const = 0;
  /// The loaded RGB-D frame `number`; nullptr for fragments (no image).
  virtual const RgbdFrame* rgbd(int number) const = 0;
  /// Drops loaded frames other than those listed (bounds memory on long runs).
  virtual void keepOnly(std::initializer_list<int> numbers) = 0;
};

}  // namespace cmhanet::tools
