// The two front ends: FPFH on the feature grid, and the CMHANet network.
#include "cmhanet/core/errors.hpp"
#include "cmhanet/core/stopwatch.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/registration/front_end.hpp"
#include "cmhanet/registration/registration.hpp"

namespace cmhanet {

namespace {

class FpfhFrontEnd final : public FeatureFrontEnd {
 public:
  explicit FpfhFrontEnd(bool mutual_filter) : mutual_filter_(mutual_filter) {}

  FrontEnd kind() const override { return FrontEnd::Classical; }
  Estimator defaultEstimator() const override { return Estimator::Ransac; }
  bool describesGeometry() const override { return true; }
  bool registersClouds() const override { return true; }
  void describe(const RgbdFrame&, const Points&, const DepthOptions&, PreparedFrame&) const override {}
  std::string unmatchable(const PreparedFrame&, const PreparedFrame&) const override { return {}; }
  Correspondences match(const PreparedFrame& source, const PreparedFrame& target) const override {
    return matchDescriptors(source.coarse, source.descriptors, target.coarse, target.descriptors, mutual_filter_);
  }
  // FPFH's plane matches count 1: at the network's plane_vote the classical
  // front end registers fewer training pairs.
  // Why: doc/decisions/model-plane-vote.md
  double ransacPlaneVote(double) const override { return 1.0; }

 private:
  bool mutual_filter_;
};

class NetworkFrontEnd final : public FeatureFrontEnd {
 public:
  explicit NetworkFrontEnd(const RegistrationOptions& options)
      : model_(model::loadModel(model::ModelOptions{options.model_path, options.device, options.threads})) {}

  FrontEnd kind() const override { return FrontEnd::Network; }
  Estimator defaultEstimator() const override { return Estimator::Lgr; }
  // The network replaces FPFH; the geometry (ICP cloud, overlap) stays classical.
  bool describesGeometry() const override { return false; }
  bool registersClouds() const override { return false; }
  void describe(const RgbdFrame& frame, const Points& points, const DepthOptions& depth,
                PreparedFrame& prepared) const override {
    const auto start = Clock::now();
    // Reuse the frame's points when they were back-projected as the model was trained.
    const DepthOptions trained = model_->depthOptions();
    const bool same = trained.depth_min == depth.depth_min && trained.depth_max == depth.depth_max && depth.stride == 1;
    prepared.encoding = same ? model_->encode(frame, points) : model_->encode(frame);
    prepared.timings.push_back({"encode", secondsSince(start)});
  }
  std::string unmatchable(const PreparedFrame& source, const PreparedFrame& target) const override {
    if (source.encoding && target.encoding) return {};
    return "frames were prepared without the network (prepare them with this registrar)";
  }
  Correspondences match(const PreparedFrame& source, const PreparedFrame& target) const override {
    return model_->match(*source.encoding, *target.encoding);
  }
  // The network's plane matches count as in LGR.
  double ransacPlaneVote(double configured) const override { return configured; }
  double acceptanceRadius(double) const override { return model_->config().acceptance_radius; }
  std::shared_ptr<const PreparedFrame> forStorage(const std::shared_ptr<const PreparedFrame>& frame) const override {
    if (!frame || !frame->encoding) return frame;
    auto encoding = model_->compact(frame->encoding);
    if (encoding == frame->encoding) return frame;
    auto kept = std::make_shared<PreparedFrame>(*frame);  // the fallback cache stays shared
    kept->encoding = std::move(encoding);
    return kept;
  }
  const model::CmhanetModel* network() const override { return model_.get(); }

 private:
  std::shared_ptr<const model::CmhanetModel> model_;
};

}  // namespace

std::unique_ptr<const FeatureFrontEnd> makeFrontEnd(const RegistrationOptions& options) {
  if (options.method == "classical") return std::make_unique<FpfhFrontEnd>(options.mutual_filter);
  if (options.method != "cmhanet")
    throw InputError("method", "expected classical or cmhanet, got '" + options.method + "'");
  if (options.model_path.empty()) throw InputError("model", "method cmhanet needs a model file");
  return std::make_unique<NetworkFrontEnd>(options);
}

}  // namespace cmhanet
