#pragma once
#include <Eigen/Core>
// Benchmark records and their summary per overlap band; the JSON layout is
// read by bench/compare.py and must keep its key names.
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace cmhanet::tools {

struct PairRecord {
  int i = 0, j = 0;
  double overlap = 0.0;
  double rre_deg = 0.0;
  double rte_m = 0.0;
  double time_s = 0.0;
  bool success = false;          ///< RR criterion against ground truth (< 15 deg, < 0.3 m)
  bool tight = false;            ///< < 2 deg, < 5 cm
  bool claimed_success = false;  ///< what the registrar itself reported
  int inliers = 0;               ///< the registrar's own quality figures
  double inlier_ratio = 0.0;
  double estimated_overlap = 0.0;
  double fitness = 0.0;  ///< ICP fitness and residual of the final pass
  double rmse = 0.0;
  double conditioning = 0.0;
  double free_space = 0.0;
  double structure_overlap = 0.0;
  double colour_agreement = 0.0;         ///< RegistrationResult::colour_agreement (NaN: not judged)
  double rival_fitness_ratio = 0.0;      ///< RegistrationResult::rival_fitness_ratio (NaN: not checked)
  double confidence = 0.0;               ///< RegistrationResult::confidence (NaN: no confidence file)
  bool confident = false;                ///< confidence >= the model's min_confidence
  std::string front_end;                 ///< RegistrationResult::front_end, as text
  bool classical_after_network = false;  ///< the network's fallback or cross-check answered
  std::string rejection = "none";        ///< RegistrationResult::rejection, as text
  double true_inlier_ratio = 0.0;        ///< IR: share of the correspondences within 10 cm under the true T
  int correspondences = 0;
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();  ///< the answer (to compare front ends offline)
};

struct BandSummary {
  std::string name;
  int n = 0;
  double rr = 0.0, tight_rr = 0.0;
  double median_rre_deg = 0.0, median_rte_m = 0.0, median_time_s = 0.0;
  double claim_agreement = 0.0;  ///< fraction of pairs where claimed_success == success
  int claimed = 0;               ///< pairs the registrar called a success ...
  double claim_precision = 1.0;  ///< ... and the share of those that were (1 when none was claimed)
  double inlier_ratio = 0.0;     ///< IR: mean over pairs of the true inlier ratio (NaN: not known)
  double fmr = 0.0;              ///< FMR: share of pairs with IR > 0.05 (NaN: not known)
  int fallbacks = 0;             ///< answers that came from the classical fallback
  /// Expected calibration error of the confidence (10 equal bins; NaN: no record has one).
  double ece = 0.0;
  int confident = 0;        ///< pairs whose confidence reaches min_confidence ...
  int confident_right = 0;  ///< ... and of them right
};

/// Expected calibration error of `confidence` against `right` over 10 equal-width
/// bins (pairs with a NaN confidence left out; NaN when none is left).
double expectedCalibrationError(const std::vector<double>& confidence, const std::vector<bool>& right);

/// "all", ">=0.6", "0.3-0.6", "<0.3".
std::vector<BandSummary> summarise(const std::vector<PairRecord>& records);

void printTable(std::ostream& out, const std::string& method, const std::vector<BandSummary>& bands);

nlohmann::json toJson(const std::string& method, const std::vector<PairRecord>& records,
                      const std::vector<BandSummary>& bands);

/// A pair's record as toJson writes it; keys a peer does not report (Open3D has no
/// correspondences) keep their defaults.
PairRecord recordFromJson(const nlohmann::json& record);
/// A band as toJson writes it (`bands[name]`).
BandSummary bandFromJson(const std::string& name, const nlohmann::json& band);

}  // namespace cmhanet::tools
