#pragma once
// The registrar's confidence: p(right | evidence), a logistic model over the
// evidence the success test computes, one per front end, fitted on training
// pairs only (bench/research/fit_confidence.py) and shipped beside the model
// file (models/cmhanet.confidence.json). "Right" is the benchmark's: within
// 15 deg and 0.3 m of the ground truth.
#include <array>
#include <string>
#include <vector>

namespace cmhanet {

struct RegistrationResult;
enum class FrontEnd;

/// The evidence the confidence reads, in the order of confidenceFeatureNames().
std::vector<double> confidenceFeatures(const RegistrationResult& result);
/// overlap, fitness, rmse_mm, inlier_ratio, log_inliers, free_space,
/// structure_overlap, colour_agreement, colour_unjudged, log_conditioning, log_matches.
const std::vector<std::string>& confidenceFeatureNames();

class ConfidenceModel {
 public:
  /// Reads the JSON file fit_confidence.py writes; throws InputError naming the
  /// field when it is not one (another feature list, sizes that differ, NaN).
  static ConfidenceModel load(const std::string& path);
  /// The file beside a model: cmhanet.pt -> cmhanet.confidence.json.
  static std::string pathFor(const std::string& model_path);

  /// p(right) of a result of front end `front_end` (the classical weights for the
  /// classical fallback's answers).
  double of(const RegistrationResult& result, FrontEnd front_end) const;
  /// The threshold chosen on the training side (a claim needs at least this).
  double minConfidence() const { return min_confidence_; }
  /// The hash of the model file the network's weights were fitted with.
  const std::string& modelHash() const { return model_hash_; }

 private:
  struct Weights {
    std::vector<double> mean, scale, weights;
    double bias = 0.0;
  };
  Weights network_, classical_;
  double min_confidence_ = 0.5;
  std::string model_hash_;
};

}  // namespace cmhanet
