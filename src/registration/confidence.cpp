#include "cmhanet/registration/confidence.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/registration/registration.hpp"

namespace cmhanet {

const std::vector<std::string>& confidenceFeatureNames() {
  static const std::vector<std::string> names{
      "overlap",           "fitness",          "rmse_mm",         "inlier_ratio",     "log_inliers", "free_space",
      "structure_overlap", "colour_agreement", "colour_unjudged", "log_conditioning", "log_matches"};
  return names;
}

std::vector<double> confidenceFeatures(const RegistrationResult& r) {
  const bool unjudged = std::isnan(r.colour_agreement);
  // Logarithms for the counts and the conditioning: their effect saturates.
  return {r.overlap,
          r.fitness,
          1000.0 * r.rmse,
          r.inlier_ratio,
          std::log1p(std::max(0, r.inliers)),
          r.free_space,
          r.structure_overlap,
          unjudged ? 0.0 : r.colour_agreement,
          unjudged ? 1.0 : 0.0,
          std::log10(std::max(r.conditioning, 0.0) + 1e-9),
          std::log1p(static_cast<double>(r.correspondences.size()))};
}

namespace {

std::vector<double> numbers(const nlohmann::json& j, const std::string& field, size_t count) {
  if (!j.is_array() || j.size() != count)
    throw InputError(field, "needs " + std::to_string(count) + " numbers (one per feature)");
  std::vector<double> out;
  for (const auto& v : j) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) throw InputError(field, "holds a value that is not finite");
    out.push_back(v.get<double>());
  }
  return out;
}

}  // namespace

ConfidenceModel ConfidenceModel::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("confidence", "cannot read " + path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("confidence", path + " is not JSON: " + e.what());
  }
  if (j.value("features", std::vector<std::string>{}) != confidenceFeatureNames())
    throw InputError("confidence.features", path + " was fitted on other features");
  ConfidenceModel model;
  const size_t n = confidenceFeatureNames().size();
  for (const char* name : {"network", "classical"}) {
    const std::string field = std::string("confidence.") + name;
    if (!j.contains("front_ends") || !j["front_ends"].contains(name)) throw InputError(field, "is missing");
    const nlohmann::json& f = j["front_ends"][name];
    Weights w{numbers(f.value("mean", nlohmann::json()), field + ".mean", n),
              numbers(f.value("scale", nlohmann::json()), field + ".scale", n),
              numbers(f.value("weights", nlohmann::json()), field + ".weights", n), f.value("bias", 0.0)};
    for (double s : w.scale)
      if (!(s > 0.0)) throw InputError(field + ".scale", "needs values > 0");
    (std::string(name) == "network" ? model.network_ : model.classical_) = std::move(w);
  }
  model.min_confidence_ = j.value("min_confidence", 0.5);
  if (!(model.min_confidence_ >= 0.0 && model.min_confidence_ <= 1.0))
    throw InputError("confidence.min_confidence", "needs a value in [0, 1]");
  model.model_hash_ = j.value("model_hash", "");
  return model;
}

std::string ConfidenceModel::pathFor(const std::string& model_path) {
  const size_t dot = model_path.rfind(".pt");
  const std::string stem =
      dot != std::string::npos && dot + 3 == model_path.size() ? model_path.substr(0, dot) : model_path;
  return stem + ".confidence.json";
}

double ConfidenceModel::of(const RegistrationResult& result, FrontEnd front_end) const {
  const Weights& w = front_end == FrontEnd::Network ? network_ : classical_;
  const std::vector<double> x = confidenceFeatures(result);
  double z = w.bias;
  for (size_t k = 0; k < x.size(); ++k) z += w.weights[k] * (x[k] - w.mean[k]) / w.scale[k];
  return 1.0 / (1.0 + std::exp(-z));
}

}  // namespace cmhanet
