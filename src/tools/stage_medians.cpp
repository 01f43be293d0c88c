#include "stage_medians.hpp"

#include <algorithm>
#include <iomanip>

namespace cmhanet::tools {

void StageMedians::add(Samples& into, const std::vector<StageTiming>& timings) {
  for (const auto& t : timings) {
    auto it = std::find_if(into.begin(), into.end(), [&](const auto& s) { return s.first == t.stage; });
    if (it == into.end()) it = into.insert(into.end(), {t.stage, {}});
    it->second.push_back(t.seconds);
  }
}

std::vector<std::pair<std::string, double>> StageMedians::medians(const Samples& samples) {
  std::vector<std::pair<std::string, double>> out;
  for (auto [stage, values] : samples) {
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    out.emplace_back(stage, 1000.0 * values[values.size() / 2]);
  }
  return out;
}

void StageMedians::print(std::ostream& out) const {
  const auto line = [&](const char* what, const Samples& samples) {
    out << "median ms per " << what << ":";
    for (const auto& [stage, ms] : medians(samples))
      out << "  " << stage << " " << std::fixed << std::setprecision(1) << ms;
    out << "\n";
  };
  line("frame", frame_);
  line("pair ", pair_);
}

nlohmann::json StageMedians::toJson() const {
  nlohmann::json j;
  for (const auto& [stage, ms] : medians(frame_)) j["frame"][stage] = ms;
  for (const auto& [stage, ms] : medians(pair_)) j["pair"][stage] = ms;
  return j;
}

}  // namespace cmhanet::tools
