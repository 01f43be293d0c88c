#pragma once
// Median time of every registration stage over a benchmark: per frame
// (back-projection, grids, normals, FPFH or the network's encoder) and per pair
// (matching, estimation, ICP). The speed targets are stated per stage.
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "cmhanet/registration/registration.hpp"

namespace cmhanet::tools {

class StageMedians {
 public:
  void addFrame(const std::vector<StageTiming>& timings) { add(frame_, timings); }
  void addPair(const std::vector<StageTiming>& timings) { add(pair_, timings); }

  /// "median ms per frame: ..." and "median ms per pair: ..." lines.
  void print(std::ostream& out) const;
  nlohmann::json toJson() const;

 private:
  using Samples = std::vector<std::pair<std::string, std::vector<double>>>;  // stage order kept
  static void add(Samples& into, const std::vector<StageTiming>& timings);
  static std::vector<std::pair<std::string, double>> medians(const Samples& samples);

  Samples frame_, pair_;
};

}  // namespace cmhanet::tools
