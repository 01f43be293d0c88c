#pragma once
// The CMHANet runtime: loads the TorchScript model exported by
// training/export.py, encodes frames (cacheable) and matches two encodings
// into weighted correspondences grouped by superpoint pair.
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cmhanet/correspondence.hpp"
#include "cmhanet/depth_projection.hpp"
#include "cmhanet/kpconv_pyramid.hpp"
#include "cmhanet/rgbd_frame.hpp"

namespace cmhanet::model {

/// A model file that cannot be used: missing, corrupt, or of a format or
/// config this runtime does not understand. The message names the file.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What the runtime needs from the config embedded in the model file.
struct ModelConfig {
  std::string format;
  PyramidOptions pyramid;
  float depth_min = 0.1f, depth_max = 4.0f;
  double acceptance_radius = 0.1;
  long parameters = 0;
  long training_step = -1;
  std::string raw_json;
};

/// The network's per-frame output (opaque to callers; cache it for keyframes).
struct FrameEncoding;

struct ModelOptions {
  std::string path;
  std::string device = "cpu";  ///< "cpu" or "cuda"; cuda without CUDA is an error, never a fall-back
  int threads = 2;
};

class CmhanetModel {
 public:
  /// Throws ModelError naming the file and what is wrong. Runs the model once
  /// on a synthetic frame (warmUp) before returning.
  explicit CmhanetModel(const ModelOptions& options);
  ~CmhanetModel();

  const ModelConfig& config() const;
  const std::string& path() const;
  /// FNV-1a 64 of the file, hex: identifies the model in diagnostics.
  const std::string& hash() const;

  /// Back-projects, builds the pyramid and runs the encoders. Throws InputError on bad frames.
  std::shared_ptr<const FrameEncoding> encode(const RgbdFrame& frame) const;

  /// The same, from this frame's camera-frame points when the caller has
  /// already back-projected them with depthOptions() (saves a pass over the image).
  std::shared_ptr<const FrameEncoding> encode(const RgbdFrame& frame, const Points& camera_points) const;

  /// The back-projection the model was trained with.
  DepthOptions depthOptions() const;

  /// Correspondences source -> target; `group` is the superpoint pair index.
  Correspondences match(const FrameEncoding& source, const FrameEncoding& target) const;

  /// Memory the cached encoding holds (its tensors' bytes).
  size_t encodingBytes(const FrameEncoding& encoding) const;

  /// Writes the encoding's tensors (and, when given, the match) as a pickled dict
  /// readable by torch.load: the parity test compares them with the Python model.
  void dump(const FrameEncoding& encoding, const std::string& path) const;
  /// Same for the raw output of match() (superpoint pairs and their scores included).
  void dumpMatch(const FrameEncoding& source, const FrameEncoding& target, const std::string& path) const;

 private:
  void warmUp() const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cmhanet::model
