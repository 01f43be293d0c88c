#pragma once
// The CMHANet runtime: loads the TorchScript model exported by
// training/export.py, encodes frames (cacheable) and matches two encodings
// into weighted correspondences grouped by superpoint pair.
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cmhanet/features/correspondence.hpp"
#include "cmhanet/features/kpconv_pyramid.hpp"
#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet/geometry/rgbd_frame.hpp"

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

/// The network, as the registrar and the tools use it. The implementation lives
/// in libcmhanet_model.so with libtorch, loaded by loadModel() on first use: a
/// process on the classical front end never loads libtorch.
class CmhanetModel {
 public:
  virtual ~CmhanetModel() = default;

  virtual const ModelConfig& config() const = 0;
  virtual const std::string& path() const = 0;
  /// FNV-1a 64 of the file, hex: identifies the model in diagnostics.
  virtual const std::string& hash() const = 0;

  /// Back-projects, builds the pyramid and runs the encoders. Throws InputError on bad frames.
  virtual std::shared_ptr<const FrameEncoding> encode(const RgbdFrame& frame) const = 0;

  /// The same, from this frame's camera-frame points when the caller has
  /// already back-projected them with depthOptions() (saves a pass over the image).
  virtual std::shared_ptr<const FrameEncoding> encode(const RgbdFrame& frame, const Points& camera_points) const = 0;

  /// The back-projection the model was trained with.
  virtual DepthOptions depthOptions() const = 0;

  /// Correspondences source -> target; `group` is the superpoint pair index.
  virtual Correspondences match(const FrameEncoding& source, const FrameEncoding& target) const = 0;

  /// The encoding without the frame memory encode built beside it (what match can
  /// build again: ~10 MB of a frame's ~11), for a keyframe kept for later. Its
  /// matches are the same, each a few ms slower (match rebuilds the memory). The
  /// same pointer when there is nothing to drop.
  virtual std::shared_ptr<const FrameEncoding> compact(const std::shared_ptr<const FrameEncoding>& encoding) const = 0;

  /// Memory the encoding holds (its tensors' bytes; compact() for what a keyframe keeps).
  virtual size_t encodingBytes(const FrameEncoding& encoding) const = 0;

  /// Writes the encoding's tensors (those compact() keeps) as a pickled dict
  /// readable by torch.load: the parity test compares them with the Python model.
  virtual void dump(const FrameEncoding& encoding, const std::string& path) const = 0;
  /// Same for the raw output of match() (superpoint pairs and their scores included).
  virtual void dumpMatch(const FrameEncoding& source, const FrameEncoding& target, const std::string& path) const = 0;
};

/// Loads the model file (libcmhanet_model.so first, from beside the library that
/// calls this, else from the library path). Throws ModelError naming the file
/// and what is wrong, or naming the runtime library when that cannot be loaded.
/// Runs the model once on a synthetic frame before returning.
std::shared_ptr<const CmhanetModel> loadModel(const ModelOptions& options);

}  // namespace cmhanet::model
