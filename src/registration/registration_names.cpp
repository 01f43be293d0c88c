#include <algorithm>
#include <utility>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "cmhanet/registration/registration.hpp"

// The registration types' names (for display and JSON) and small helpers.

namespace cmhanet {

Estimator estimatorFromString(const std::string& name) {
  if (name == "auto") return Estimator::Auto;
  if (name == "ransac") return Estimator::Ransac;
  if (name == "lgr") return Estimator::Lgr;
  if (name == "svd") return Estimator::WeightedSvd;
  throw InputError("estimator", "expected auto, ransac, lgr or svd, got '" + name + "'");
}

std::string toString(Estimator estimator) {
  switch (estimator) {
    case Estimator::Auto:
      return "auto";
    case Estimator::Ransac:
      return "ransac";
    case Estimator::Lgr:
      return "lgr";
    case Estimator::WeightedSvd:
      return "svd";
  }
  return "unknown";
}

std::string toString(FrontEnd front_end) {
  switch (front_end) {
    case FrontEnd::Classical:
      return "classical";
    case FrontEnd::Network:
      return "cmhanet";
    case FrontEnd::ClassicalFallback:
      return "classical (fallback)";
    case FrontEnd::ClassicalCrossCheck:
      return "classical (cross-check)";
  }
  return "unknown";
}

std::string toString(Rejection rejection) {
  switch (rejection) {
    case Rejection::None:
      return "none";
    case Rejection::NothingToRegister:
      return "nothing to register";
    case Rejection::NoConsensus:
      return "no consensus";
    case Rejection::FailedTest:
      return "failed the success test";
    case Rejection::Ambiguous:
      return "ambiguous";
  }
  return "unknown";
}

std::vector<std::string> successTermNames(unsigned terms) {
  static const std::pair<SuccessTerm, const char*> names[] = {{kInliers, "inliers"},
                                                              {kInlierRatio, "inlier ratio"},
                                                              {kOverlap, "overlap"},
                                                              {kFitness, "ICP fitness"},
                                                              {kResidual, "ICP residual"},
                                                              {kFreeSpace, "free-space violation"},
                                                              {kStructureOverlap, "structure overlap"},
                                                              {kColourAgreement, "colour agreement"}};
  std::vector<std::string> out;
  for (const auto& [term, name] : names)
    if (terms & term) out.push_back(name);
  return out;
}

void accumulateTimings(std::vector<StageTiming>& into, const std::vector<StageTiming>& from) {
  for (const auto& stage : from) {
    auto it = std::find_if(into.begin(), into.end(), [&](const StageTiming& t) { return t.stage == stage.stage; });
    if (it == into.end())
      into.push_back(stage);
    else
      it->seconds += stage.seconds;
  }
}

double totalSeconds(const std::vector<StageTiming>& timings) {
  double total = 0.0;
  for (const auto& t : timings) total += t.seconds;
  return total;
}

double RegistrationResult::totalSeconds() const { return cmhanet::totalSeconds(timings); }

bool UniquenessWaiver::needsCheck(const Eigen::Matrix4d& T) const {
  return posesApart(T, T_target_source, degrees, metres);
}

}  // namespace cmhanet
