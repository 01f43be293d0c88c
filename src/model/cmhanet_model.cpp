#include "cmhanet/model/cmhanet_model.hpp"

#include <ATen/Parallel.h>
#include <dlfcn.h>

#include "cmhanet/io/file_hash.hpp"
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/cuda.h>
#include <torch/script.h>
#include <torch/serialize.h>
#include <torch/version.h>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"
#include "match_output.hpp"

namespace cmhanet::model {

namespace {

// Debian's OpenBLAS (libopenblas0-pthread) keeps its own thread pool beside
// libtorch's OpenMP one; on a small machine the two fight, and single-threaded
// BLAS makes encode and match much faster and far steadier (libtorch still
// runs its own threads across operators). Looked up at run time: other BLAS
// builds have no such call and are left alone.
void singleThreadedBlas() {
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(1);
}

// glibc hands every freed block over 128 kB (adaptively up to 32 MB) back to
// the kernel, so each encode would page-fault its large tensors in afresh (the
// pairwise geometry of 300 superpoints alone is several MB): keeping freed
// memory in the heap makes the encoder faster. 32 MB is the largest mmap
// threshold every 64-bit glibc accepts; the trim threshold is only raised when
// that took, as setting it alone would pin the mmap threshold at 128 kB.
// Process-wide (every nodelet in the manager), and it only changes when memory
// goes back to the system, not how much is used at the peak.
// Two arenas: with one per thread (glibc's default, up to 8 per core) every
// thread that encodes (keyframe checks, relocalisation, the register service,
// libtorch's workers) keeps its own freed working set, and the node's memory
// grows with the number of threads instead of with the work.
void keepFreedMemoryInHeap() {
#ifdef __GLIBC__
  if (mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1) mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_ARENA_MAX, 2);
#endif
}

constexpr const char* kFormat = "cmhanet-torchscript-1";

ModelConfig parseConfig(const std::string& json, const std::string& path) {
  ModelConfig c;
  c.raw_json = json;
  try {
    const auto j = nlohmann::json::parse(json);
    c.format = j.value("format", "");
    if (c.format != kFormat)
      throw ModelError(path + ": model format '" + c.format + "' is not '" + kFormat +
                       "' (export it again with training/export.py)");
    const auto& p = j.at("pyramid");
    c.pyramid.num_stages = p.at("num_stages").get<int>();
    c.pyramid.voxel = p.at("voxel").get<float>();
    c.pyramid.radius_factor = p.at("radius_factor").get<float>();
    c.pyramid.neighbor_limits = p.at("neighbor_limits").get<std::vector<int>>();
    c.depth_min = j.at("data").at("depth_min").get<float>();
    c.depth_max = j.at("data").at("depth_max").get<float>();
    c.acceptance_radius = j.at("matching").at("acceptance_radius").get<double>();
    c.parameters = j.value("parameters", 0L);
    if (j.contains("training_step") && !j.at("training_step").is_null()) c.training_step = j.at("training_step");
  } catch (const nlohmann::json::exception& e) {
    throw ModelError(path + ": config.json inside the model is incomplete or not JSON (" + e.what() + ")");
  }
  if (static_cast<int>(c.pyramid.neighbor_limits.size()) != c.pyramid.num_stages)
    throw ModelError(path + ": config has " + std::to_string(c.pyramid.neighbor_limits.size()) +
                     " neighbour limits for " + std::to_string(c.pyramid.num_stages) + " stages");
  return c;
}

at::Tensor pointsTensor(const Points& points) {
  return torch::from_blob(const_cast<float*>(points.data()), {points.rows(), 3}, torch::kFloat32).clone();
}

at::Tensor indexTensor(const NeighborIndices& indices) {
  return torch::from_blob(const_cast<int*>(indices.data()), {indices.rows(), indices.cols()}, torch::kInt32)
      .to(torch::kInt64);
}

c10::List<at::Tensor> tensorList(const std::vector<at::Tensor>& tensors) {
  c10::List<at::Tensor> list;
  for (const auto& t : tensors) list.push_back(t);
  return list;
}

/// A synthetic room corner seen from 1 m above the floor (floor, back wall at
/// 2.5 m, side wall), with a checkered image: enough structure for every pyramid
/// stage and every network branch to run.
RgbdFrame warmUpFrame() {
  RgbdFrame frame;
  frame.depth_intrinsics = CameraIntrinsics::fromMatrix(
      (Eigen::Matrix3d() << 525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0).finished(), 640, 480);
  frame.depth = cv::Mat(480, 640, CV_32FC1);
  frame.color = cv::Mat(480, 640, CV_8UC3);
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const double x = (u - 319.5) / 525.0, y = (v - 239.5) / 525.0;
      double z = 2.5;                       // back wall
      if (y > 0) z = std::min(z, 1.0 / y);  // floor 1 m below the camera
      if (x > 0) z = std::min(z, 1.2 / x);  // side wall 1.2 m to the right
      frame.depth.at<float>(v, u) = static_cast<float>(z);
      const uint8_t shade = ((u / 32 + v / 32) % 2) ? 200 : 60;
      frame.color.at<cv::Vec3b>(v, u) = cv::Vec3b(shade, static_cast<uint8_t>(u * 255 / 640), 128);
    }
  }
  return frame;
}

// A model method's dict of tensors, or a ModelError naming the file, the method
// and what it returned instead.
c10::Dict<std::string, at::Tensor> tensorDict(const c10::IValue& out, const std::string& path, const char* method) {
  if (!out.isGenericDict()) throw ModelError(path + ": '" + method + "' does not return a dict");
  c10::Dict<std::string, at::Tensor> tensors;
  for (const auto& item : out.toGenericDict()) {
    if (!item.value().isTensor())
      throw ModelError(path + ": '" + method + "' output '" + item.key().toStringRef() + "' is not a tensor");
    tensors.insert(item.key().toStringRef(), item.value().toTensor());
  }
  return tensors;
}

}  // namespace

struct FrameEncoding {
  /// What encode returned: what a keyframe keeps (~1 MB).
  c10::Dict<std::string, at::Tensor> tensors;
  /// Those and the frame's attention memory (the model's `memory` method: the geometric
  /// embedding, the image token features; ~10 MB), built once after encode so that
  /// no match builds it again; empty in a compact encoding and for model files
  /// without the method, whose match builds it itself.
  c10::Dict<std::string, at::Tensor> working;

  const c10::Dict<std::string, at::Tensor>& forMatch() const { return working.empty() ? tensors : working; }
};

// The libtorch implementation; the library's one entry point is
// cmhanet_model_create() below, for loadModel().
class TorchModel final : public CmhanetModel {
 public:
  explicit TorchModel(const ModelOptions& options);
  ~TorchModel() override;
  const ModelConfig& config() const override;
  const std::string& path() const override;
  const std::string& hash() const override;
  std::shared_ptr<const FrameEncoding> encode(const RgbdFrame& frame) const override;
  std::shared_ptr<const FrameEncoding> encode(const RgbdFrame& frame, const Points& camera_points) const override;
  DepthOptions depthOptions() const override;
  Correspondences match(const FrameEncoding& source, const FrameEncoding& target) const override;
  std::shared_ptr<const FrameEncoding> compact(const std::shared_ptr<const FrameEncoding>& encoding) const override;
  size_t encodingBytes(const FrameEncoding& encoding) const override;
  void dump(const FrameEncoding& encoding, const std::string& path) const override;
  void dumpMatch(const FrameEncoding& source, const FrameEncoding& target, const std::string& path) const override;

 private:
  void warmUp() const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct TorchModel::Impl {
  ModelOptions options;
  ModelConfig config;
  std::string hash;
  torch::Device device{torch::kCPU};
  mutable torch::jit::Module module;
  bool has_memory = false;  ///< the file exports `memory` (older files do not)
};

TorchModel::TorchModel(const ModelOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  const std::string& path = options.path;
  if (path.empty()) throw ModelError("model: no file given");
  if (!std::ifstream(path).good()) throw ModelError(path + ": model file does not exist or cannot be read");
  if (options.device == "cuda") {
    if (!torch::cuda::is_available())
      throw ModelError(path + ": device 'cuda' requested but CUDA is not available in this build/machine");
    impl_->device = torch::Device(torch::kCUDA);
  } else if (options.device != "cpu") {
    throw ModelError(path + ": unknown device '" + options.device + "' (cpu or cuda)");
  }
  if (options.threads > 0) at::set_num_threads(options.threads);
  singleThreadedBlas();
  keepFreedMemoryInHeap();
  // The profiling executor re-optimises the graph for each new input shape, and
  // every frame has its own point counts: plain execution is faster here.
  torch::jit::setGraphExecutorOptimize(false);
  std::unordered_map<std::string, std::string> extra{{"config.json", ""}};
  try {
    impl_->module = torch::jit::load(path, impl_->device, extra);
  } catch (const c10::Error& e) {
    throw ModelError(path + ": not a TorchScript model this libtorch (" + std::string(TORCH_VERSION) +
                     ") can load: " + std::string(e.what_without_backtrace()).substr(0, 300));
  }
  if (extra["config.json"].empty()) throw ModelError(path + ": no config.json inside (export with training/export.py)");
  impl_->config = parseConfig(extra["config.json"], path);
  impl_->config.pyramid.threads = std::max(1, options.threads);
  for (const char* method : {"encode", "match"})
    if (!impl_->module.find_method(method)) throw ModelError(path + ": the model has no '" + method + "' method");
  impl_->has_memory = impl_->module.find_method("memory").has_value();
  impl_->module.eval();
  impl_->hash = fileHash(path);
  warmUp();
}

void TorchModel::warmUp() const {
  // libtorch sets up its thread pool, allocator caches and the interpreter's
  // plans on the first calls (about a second here): pay that at load, not on
  // a live frame. It also refuses a file whose methods load but cannot run.
  try {
    const RgbdFrame frame = warmUpFrame();
    const auto encoding = encode(frame);
    match(*encoding, *encoding);
  } catch (const std::exception& e) {
    throw ModelError(impl_->options.path + ": the model does not run on a test frame (" + e.what() + ")");
  }
}

TorchModel::~TorchModel() = default;

const ModelConfig& TorchModel::config() const { return impl_->config; }
const std::string& TorchModel::path() const { return impl_->options.path; }
const std::string& TorchModel::hash() const { return impl_->hash; }

DepthOptions TorchModel::depthOptions() const {
  DepthOptions depth;
  depth.depth_min = impl_->config.depth_min;
  depth.depth_max = impl_->config.depth_max;
  return depth;
}

std::shared_ptr<const FrameEncoding> TorchModel::encode(const RgbdFrame& frame) const {
  if (frame.color.empty()) throw InputError("color", "CMHANet needs the colour image");
  return encode(frame, depthToPoints(frame, depthOptions()).points);
}

std::shared_ptr<const FrameEncoding> TorchModel::encode(const RgbdFrame& frame, const Points& camera_points) const {
  const ModelConfig& c = impl_->config;
  if (frame.color.empty()) throw InputError("color", "CMHANet needs the colour image");
  const Points points = gridSubsample(camera_points, c.pyramid.voxel);
  const KpconvPyramid pyramid = buildKpconvPyramid(points, c.pyramid);
  std::vector<at::Tensor> pts, nbr, sub, up;
  for (const auto& p : pyramid.points) pts.push_back(pointsTensor(p).to(impl_->device));
  for (const auto& n : pyramid.neighbors) nbr.push_back(indexTensor(n).to(impl_->device));
  for (const auto& n : pyramid.subsampling) sub.push_back(indexTensor(n).to(impl_->device));
  for (const auto& n : pyramid.upsampling) up.push_back(indexTensor(n).to(impl_->device));
  cv::Mat rgb = frame.color;
  if (!rgb.isContinuous()) rgb = rgb.clone();
  at::Tensor image = torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8)
                         .permute({2, 0, 1})
                         .to(torch::kFloat32)
                         .div(255.0)
                         .contiguous()
                         .to(impl_->device);
  // The points are in the depth camera's frame; an unregistered colour camera
  // sees them through its own lens from where it sits.
  const bool registered = frame.depth_registered_to_color;
  const auto& K = registered ? frame.depth_intrinsics : frame.color_intrinsics;
  at::Tensor Kt = torch::tensor({static_cast<float>(K.fx), 0.f, static_cast<float>(K.cx), 0.f, static_cast<float>(K.fy),
                                 static_cast<float>(K.cy), 0.f, 0.f, 1.f})
                      .reshape({3, 3})
                      .to(impl_->device);
  const Eigen::Matrix4f T_cam_points =
      registered ? Eigen::Matrix4f::Identity() : Eigen::Matrix4f(frame.T_color_depth.matrix().cast<float>());
  // Eigen is column-major: the row-major copy torch reads is the transpose.
  const Eigen::Matrix<float, 4, 4, Eigen::RowMajor> T_rows = T_cam_points;
  at::Tensor T = torch::from_blob(const_cast<float*>(T_rows.data()), {4, 4}, torch::kFloat32).clone().to(impl_->device);

  torch::NoGradGuard no_grad;
  auto out = impl_->module.get_method("encode")(
      {tensorList(pts), tensorList(nbr), tensorList(sub), tensorList(up), image, Kt, T});
  auto encoding = std::make_shared<FrameEncoding>();
  encoding->tensors = tensorDict(out, impl_->options.path, "encode");
  // Older model files also return the image tokens, which feed the training
  // loss only; an encoding keeps only what match reads.
  encoding->tensors.erase("tokens");
  if (impl_->has_memory)
    encoding->working =
        tensorDict(impl_->module.get_method("memory")({encoding->tensors}), impl_->options.path, "memory");
  return encoding;
}

std::shared_ptr<const FrameEncoding> TorchModel::compact(const std::shared_ptr<const FrameEncoding>& encoding) const {
  if (!encoding || encoding->working.empty()) return encoding;
  auto kept = std::make_shared<FrameEncoding>();
  kept->tensors = encoding->tensors;  // c10::Dict shares; neither is changed after encode
  return kept;
}

Correspondences TorchModel::match(const FrameEncoding& source, const FrameEncoding& target) const {
  torch::NoGradGuard no_grad;
  const c10::IValue result = impl_->module.get_method("match")({source.forMatch(), target.forMatch()});
  if (!result.isGenericDict()) throw ModelError(impl_->options.path + ": 'match' does not return a dict");
  const auto out = result.toGenericDict();
  const auto tensor = [&](const char* key) {
    if (!out.contains(key) || !out.at(key).isTensor())
      throw ModelError(impl_->options.path + ": 'match' output has no tensor '" + key + "'");
    return out.at(key).toTensor();
  };
  try {
    return correspondencesFromMatch(tensor("source"), tensor("target"), tensor("weight"), tensor("group"));
  } catch (const ModelError& e) {
    throw ModelError(impl_->options.path + ": " + e.what());
  }
}

namespace {

void pickleToFile(const c10::Dict<std::string, at::Tensor>& tensors, const std::string& path) {
  c10::Dict<std::string, at::Tensor> cpu;
  for (const auto& item : tensors) cpu.insert(item.key(), item.value().to(torch::kCPU));
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(cpu));
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError("dump", "cannot write '" + path + "'");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

size_t TorchModel::encodingBytes(const FrameEncoding& encoding) const {
  size_t bytes = 0;
  for (const auto& item : encoding.forMatch()) bytes += item.value().numel() * item.value().element_size();
  return bytes;
}

void TorchModel::dump(const FrameEncoding& encoding, const std::string& path) const {
  pickleToFile(encoding.tensors, path);
}

void TorchModel::dumpMatch(const FrameEncoding& source, const FrameEncoding& target, const std::string& path) const {
  torch::NoGradGuard no_grad;
  auto out = impl_->module.get_method("match")({source.forMatch(), target.forMatch()}).toGenericDict();
  c10::Dict<std::string, at::Tensor> tensors;
  for (const auto& item : out) tensors.insert(item.key().toStringRef(), item.value().toTensor());
  pickleToFile(tensors, path);
}

}  // namespace cmhanet::model

// What loadModel() looks up after dlopen. Exceptions (ModelError, InputError)
// pass through: caller and library are C++ built by the same compiler.
extern "C" __attribute__((visibility("default"))) cmhanet::model::CmhanetModel* cmhanet_model_create(
    const cmhanet::model::ModelOptions* options) {
  return new cmhanet::model::TorchModel(*options);
}
