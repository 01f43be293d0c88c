#include "bench_table.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <limits>

namespace cmhanet::tools {

namespace {

std::vector<double> rowMajor(const Eigen::Matrix4d& T) {
  std::vector<double> values;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) values.push_back(T(r, c));
  return values;
}

// `into` keeps its default when the record has no such key (or null).
template <typename T>
void readKey(const nlohmann::json& j, const char* key, T& into) {
  if (j.contains(key) && !j[key].is_null()) into = j[key].get<T>();
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t mid = values.size() / 2;
  return values.size() % 2 ? values[mid] : 0.5 * (values[mid - 1] + values[mid]);
}

BandSummary summariseBand(const std::string& name, const std::vector<PairRecord>& records,
                          const std::function<bool(double)>& in_band) {
  BandSummary band;
  band.name = name;
  std::vector<double> rre, rte, time;
  int hits = 0, tight = 0, agree = 0, claimed_right = 0, matched = 0;
  double ir_sum = 0.0;
  std::vector<double> confidence;
  std::vector<bool> right;
  for (const auto& r : records) {
    if (!in_band(r.overlap)) continue;
    ++band.n;
    confidence.push_back(r.confidence);
    right.push_back(r.success);
    band.confident += r.confident;
    band.confident_right += r.confident && r.success;
    hits += r.success;
    tight += r.tight;
    agree += r.claimed_success == r.success;
    band.claimed += r.claimed_success;
    claimed_right += r.claimed_success && r.success;
    ir_sum += r.true_inlier_ratio;
    matched += r.true_inlier_ratio > 0.05;
    band.fallbacks += r.classical_after_network;
    rre.push_back(r.rre_deg);
    rte.push_back(r.rte_m);
    time.push_back(r.time_s);
  }
  if (band.n == 0) return band;
  band.rr = static_cast<double>(hits) / band.n;
  band.tight_rr = static_cast<double>(tight) / band.n;
  band.claim_agreement = static_cast<double>(agree) / band.n;
  band.claim_precision = band.claimed ? static_cast<double>(claimed_right) / band.claimed : 1.0;
  band.inlier_ratio = ir_sum / band.n;
  // A peer without correspondences (its records' IR NaN) has neither IR nor FMR.
  band.fmr = std::isnan(band.inlier_ratio) ? band.inlier_ratio : static_cast<double>(matched) / band.n;
  band.median_rre_deg = median(rre);
  band.median_rte_m = median(rte);
  band.median_time_s = median(time);
  band.ece = expectedCalibrationError(confidence, right);
  return band;
}

}  // namespace

double expectedCalibrationError(const std::vector<double>& confidence, const std::vector<bool>& right) {
  constexpr int kBins = 10;
  double count[kBins] = {}, said[kBins] = {}, were[kBins] = {};
  int n = 0;
  for (size_t k = 0; k < confidence.size(); ++k) {
    if (std::isnan(confidence[k])) continue;
    const int bin = std::clamp(static_cast<int>(confidence[k] * kBins), 0, kBins - 1);
    ++count[bin];
    said[bin] += confidence[k];
    were[bin] += right[k];
    ++n;
  }
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  double ece = 0.0;
  for (int b = 0; b < kBins; ++b)
    if (count[b] > 0) ece += std::abs(said[b] - were[b]) / n;
  return ece;
}

std::vector<BandSummary> summarise(const std::vector<PairRecord>& records) {
  return {summariseBand("all", records, [](double) { return true; }),
          summariseBand(">=0.6", records, [](double o) { return o >= 0.6; }),
          summariseBand("0.3-0.6", records, [](double o) { return o >= 0.3 && o < 0.6; }),
          summariseBand("<0.3", records, [](double o) { return o < 0.3; })};
}

void printTable(std::ostream& out, const std::string& method, const std::vector<BandSummary>& bands) {
  out << "method: " << method << "\n";
  out << std::left << std::setw(9) << "overlap" << std::right << std::setw(5) << "n" << std::setw(8) << "RR"
      << std::setw(10) << "tight RR" << std::setw(14) << "med RRE(deg)" << std::setw(12) << "med RTE(m)"
      << std::setw(12) << "med t(ms)" << std::setw(12) << "claim ok" << std::setw(12) << "claim prec" << std::setw(7)
      << "IR" << std::setw(8) << "FMR" << std::setw(10) << "fallback" << std::setw(7) << "ECE" << std::setw(12)
      << "confident"
      << "\n";
  for (const auto& b : bands) {
    out << std::left << std::setw(9) << b.name << std::right << std::setw(5) << b.n << std::fixed
        << std::setprecision(1) << std::setw(7) << 100.0 * b.rr << "%" << std::setw(9) << 100.0 * b.tight_rr << "%"
        << std::setprecision(2) << std::setw(14) << b.median_rre_deg << std::setprecision(3) << std::setw(12)
        << b.median_rte_m << std::setprecision(0) << std::setw(12) << 1000.0 * b.median_time_s << std::setprecision(1)
        << std::setw(11) << 100.0 * b.claim_agreement << "%" << std::setw(11) << 100.0 * b.claim_precision << "%";
    if (std::isnan(b.inlier_ratio))
      out << std::setw(6) << "-"
          << " " << std::setw(7) << "-"
          << " ";
    else
      out << std::setw(6) << 100.0 * b.inlier_ratio << "%" << std::setw(7) << 100.0 * b.fmr << "%";
    out << std::setw(10) << b.fallbacks;
    if (std::isnan(b.ece))
      out << std::setw(7) << "-";
    else
      out << std::setprecision(3) << std::setw(7) << b.ece;
    // Right of those whose confidence reaches min_confidence.
    out << std::setw(12) << (std::to_string(b.confident_right) + "/" + std::to_string(b.confident)) << "\n";
  }
}

nlohmann::json toJson(const std::string& method, const std::vector<PairRecord>& records,
                      const std::vector<BandSummary>& bands) {
  nlohmann::json j;
  j["method"] = method;
  j["pairs"] = nlohmann::json::array();
  for (const auto& r : records)
    j["pairs"].push_back({{"i", r.i},
                          {"j", r.j},
                          {"overlap", r.overlap},
                          {"rre_deg", r.rre_deg},
                          {"rte_m", r.rte_m},
                          {"time_s", r.time_s},
                          {"success", r.success},
                          {"tight", r.tight},
                          {"claimed_success", r.claimed_success},
                          {"inliers", r.inliers},
                          {"inlier_ratio", r.inlier_ratio},
                          {"estimated_overlap", r.estimated_overlap},
                          {"fitness", r.fitness},
                          {"rmse", r.rmse},
                          {"conditioning", r.conditioning},
                          {"free_space", r.free_space},
                          {"structure_overlap", r.structure_overlap},
                          {"colour_agreement", r.colour_agreement},
                          {"rival_fitness_ratio", r.rival_fitness_ratio},
                          {"confidence", r.confidence},
                          {"confident", r.confident},
                          {"front_end", r.front_end},
                          {"classical_after_network", r.classical_after_network},
                          {"rejection", r.rejection},
                          {"true_inlier_ratio", r.true_inlier_ratio},
                          {"correspondences", r.correspondences},
                          {"T_target_source", rowMajor(r.T_target_source)}});
  j["bands"] = nlohmann::json::object();
  for (const auto& b : bands)
    j["bands"][b.name] = {{"n", b.n},
                          {"rr", b.rr},
                          {"tight_rr", b.tight_rr},
                          {"median_rre_deg", b.median_rre_deg},
                          {"median_rte_m", b.median_rte_m},
                          {"median_time_s", b.median_time_s},
                          {"claim_agreement", b.claim_agreement},
                          {"claimed", b.claimed},
                          {"claim_precision", b.claim_precision},
                          {"inlier_ratio", b.inlier_ratio},
                          {"fmr", b.fmr},
                          {"fallbacks", b.fallbacks},
                          {"ece", b.ece},
                          {"confident", b.confident},
                          {"confident_right", b.confident_right}};
  return j;
}

PairRecord recordFromJson(const nlohmann::json& j) {
  PairRecord r;
  readKey(j, "i", r.i);
  readKey(j, "j", r.j);
  readKey(j, "overlap", r.overlap);
  readKey(j, "rre_deg", r.rre_deg);
  readKey(j, "rte_m", r.rte_m);
  readKey(j, "time_s", r.time_s);
  readKey(j, "success", r.success);
  readKey(j, "tight", r.tight);
  r.claimed_success = r.success;  // a peer that claims nothing is judged by its answers
  readKey(j, "claimed_success", r.claimed_success);
  readKey(j, "inliers", r.inliers);
  readKey(j, "inlier_ratio", r.inlier_ratio);
  readKey(j, "estimated_overlap", r.estimated_overlap);
  readKey(j, "fitness", r.fitness);
  readKey(j, "rmse", r.rmse);
  readKey(j, "conditioning", r.conditioning);
  readKey(j, "free_space", r.free_space);
  readKey(j, "structure_overlap", r.structure_overlap);
  // NaN (written as null) means not judged / not checked: it stays NaN.
  r.colour_agreement = r.rival_fitness_ratio = std::numeric_limits<double>::quiet_NaN();
  readKey(j, "colour_agreement", r.colour_agreement);
  readKey(j, "rival_fitness_ratio", r.rival_fitness_ratio);
  r.confidence = std::numeric_limits<double>::quiet_NaN();  // unknown unless given
  readKey(j, "confidence", r.confidence);
  readKey(j, "confident", r.confident);
  readKey(j, "front_end", r.front_end);
  readKey(j, "classical_after_network", r.classical_after_network);
  readKey(j, "rejection", r.rejection);
  r.true_inlier_ratio = std::numeric_limits<double>::quiet_NaN();  // unknown unless given
  readKey(j, "true_inlier_ratio", r.true_inlier_ratio);
  readKey(j, "correspondences", r.correspondences);
  if (j.contains("T_target_source") && j["T_target_source"].size() == 16)
    for (int k = 0; k < 16; ++k) r.T_target_source(k / 4, k % 4) = j["T_target_source"][k].get<double>();
  return r;
}

BandSummary bandFromJson(const std::string& name, const nlohmann::json& j) {
  BandSummary b;
  b.name = name;
  readKey(j, "n", b.n);
  readKey(j, "rr", b.rr);
  readKey(j, "tight_rr", b.tight_rr);
  readKey(j, "median_rre_deg", b.median_rre_deg);
  readKey(j, "median_rte_m", b.median_rte_m);
  readKey(j, "median_time_s", b.median_time_s);
  readKey(j, "claim_agreement", b.claim_agreement);
  readKey(j, "claimed", b.claimed);
  readKey(j, "claim_precision", b.claim_precision);
  readKey(j, "inlier_ratio", b.inlier_ratio);
  readKey(j, "fmr", b.fmr);
  readKey(j, "fallbacks", b.fallbacks);
  b.ece = std::numeric_limits<double>::quiet_NaN();
  readKey(j, "ece", b.ece);
  readKey(j, "confident", b.confident);
  readKey(j, "confident_right", b.confident_right);
  if (j.contains("inlier_ratio") && j["inlier_ratio"].is_null())
    b.inlier_ratio = b.fmr = std::numeric_limits<double>::quiet_NaN();
  return b;
}

}  // namespace cmhanet::tools
