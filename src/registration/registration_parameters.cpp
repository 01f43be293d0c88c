#include "cmhanet/registration/registration_parameters.hpp"

#include <limits>
#include <string>

namespace cmhanet {

namespace {

using Options = RegistrationOptions;
using Entry = Parameter<Options>;

template <typename T, typename Field>
Entry boundTo(std::string name, std::string group, std::string doc, Field field,
              double min = -std::numeric_limits<double>::infinity(),
              double max = std::numeric_limits<double>::infinity()) {
  return boundParameter<T, Options>(std::move(name), std::move(group), std::move(doc), field, min, max);
}

std::vector<Entry> makeTable() {
  const std::string front = "front end", test = "success test";
  std::vector<Entry> t;
  Entry estimator;
  estimator.name = "estimator";
  estimator.group = front;
  estimator.doc = "pose from the matches: auto (lgr for the network, ransac for FPFH) | ransac | lgr | svd";
  estimator.choices = {"auto", "ransac", "lgr", "svd"};
  estimator.get = [](const Options& o) { return ParameterValue(toString(o.estimator)); };
  estimator.set = [](Options& o, const ParameterValue& v) {
    o.estimator = estimatorFromString(std::get<std::string>(v));
  };
  estimator.fallback = estimator.get(Options{});
  t.push_back(estimator);
  Entry device = boundTo<std::string>("device", front, "cpu | cuda, for the network",
                                      [](Options& o) -> std::string& { return o.device; });
  device.choices = {"cpu", "cuda"};
  t.push_back(device);
  t.push_back(boundTo<int>(
      "threads", front, "threads of every stage (OpenMP, libtorch)", [](Options& o) -> int& { return o.threads; }, 1,
      256));
  // Below 5 mm the grids hold every depth pixel and the front ends take minutes.
  t.push_back(boundTo<double>(
      "voxel", front, "m, feature grid; matches within 1.5 x voxel are inliers",
      [](Options& o) -> float& { return o.voxel; }, 0.005, 1.0));
  t.push_back(boundTo<double>(
      "icp_voxel", front, "m, ICP grid", [](Options& o) -> float& { return o.icp_voxel; }, 0.005, 1.0));
  t.push_back(boundTo<int>(
      "icp_iterations", front, "at most, per ICP pass", [](Options& o) -> int& { return o.icp_iterations; }, 1, 1000));
  Entry distances = boundTo<std::vector<double>>(
      "icp_distances", front, "m, one ICP pass per distance, coarse to fine ([]: 2 x and 0.8 x icp_voxel)",
      [](Options& o) -> std::vector<double>& { return o.icp_distances; }, 0.001, 1.0);
  distances.min_count = 0;
  t.push_back(distances);
  t.push_back(boundTo<double>(
      "depth_min", front, "m, nearer depth is invalid", [](Options& o) -> float& { return o.depth.depth_min; }, 0.0,
      100.0));
  t.push_back(boundTo<double>(
      "depth_max", front, "m, farther depth is invalid", [](Options& o) -> float& { return o.depth.depth_max; }, 0.01,
      100.0));
  t.push_back(boundTo<bool>("refine_icp", front, "point-to-plane ICP after the estimator (gives the covariance)",
                            [](Options& o) -> bool& { return o.refine_icp; }));
  t.push_back(boundTo<bool>("mutual_filter", front, "classical: keep only mutual nearest FPFH matches",
                            [](Options& o) -> bool& { return o.mutual_filter; }));
  t.push_back(boundTo<double>(
      "plane_vote", front,
      "lgr: what a match of dominant plane to dominant plane counts for in a pose's support "
      "(1: as any other)",
      [](Options& o) -> double& { return o.plane_vote; }, 0.0, 1.0));
  t.push_back(boundTo<int>(
      "lgr_consensus_seeds", front,
      "lgr: up to this many more candidates, each from a set of matches agreeing on their "
      "lengths (0: the groups' poses only)",
      [](Options& o) -> int& { return o.consensus.seeds; }, 0, 100000));
  t.push_back(boundTo<int>(
      "lgr_consensus_matches", front,
      "lgr: those sets come from this many most confident matches (their agreement bits cost the "
      "square)",
      [](Options& o) -> int& { return o.consensus.max_matches; }, 3, 100000));
  t.push_back(boundTo<bool>("classical_fallback", front,
                            "with a model: a rejected network result is retried with the classical front end",
                            [](Options& o) -> bool& { return o.classical_fallback; }));
  t.push_back(boundTo<bool>("cross_check", front,
                            "with the fallback: the classical front end runs on every pair and the better evidence of "
                            "two passing answers stands (twice the work)",
                            [](Options& o) -> bool& { return o.cross_check; }));
  t.push_back(boundTo<int>(
      "min_inliers", test, "success needs this many matches within the inlier threshold",
      [](Options& o) -> int& { return o.min_inliers; }, 0, 1000000));
  t.push_back(boundTo<double>(
      "min_inlier_ratio", test, "... this fraction of the matches as inliers",
      [](Options& o) -> double& { return o.min_inlier_ratio; }, 0.0, 1.0));
  t.push_back(boundTo<double>(
      "min_overlap", test, "... this estimated overlap (fraction of source points)",
      [](Options& o) -> double& { return o.min_overlap; }, 0.0, 1.0));
  t.push_back(boundTo<double>(
      "min_fitness", test, "... this ICP fitness (share of ICP points with a target within the last pass's distance)",
      [](Options& o) -> double& { return o.min_fitness; }, 0.0, 1.0));
  t.push_back(boundTo<double>(
      "max_rmse", test, "... at most this ICP point-to-plane residual (m)",
      [](Options& o) -> double& { return o.max_rmse; }, 1e-6, 1.0));
  t.push_back(boundTo<double>(
      "max_free_space", test,
      "... at most this share of either frame's points in the space the other camera saw through",
      [](Options& o) -> double& { return o.max_free_space; }, 0.0, 1.0));
  t.push_back(boundTo<double>(
      "min_structure_overlap", test, "... this overlap of what lies off each frame's dominant plane (floor, wall)",
      [](Options& o) -> double& { return o.min_structure_overlap; }, 0.0, 1.0));
  t.push_back(boundTo<double>(
      "min_colour_agreement", test,
      "... this grey-level correlation of the points ICP paired (-1: off; unjudged passes)",
      [](Options& o) -> double& { return o.min_colour_agreement; }, -1.0, 1.0));
  t.push_back(boundTo<bool>("uniqueness_check", test,
                            "... and no distinct pose found by ICP started nearby passes as well (else ambiguous)",
                            [](Options& o) -> bool& { return o.uniqueness.enabled; }));
  t.push_back(boundTo<double>(
      "uniqueness_probe_deg", test,
      "the check restarts ICP from the pose turned +- this about "
      "each axis (deg)",
      [](Options& o) -> double& { return o.uniqueness.probe_deg; }, 0.0, 90.0));
  t.push_back(boundTo<double>(
      "uniqueness_probe_m", test, "... and moved +- this along each (m)",
      [](Options& o) -> double& { return o.uniqueness.probe_m; }, 0.0, 10.0));
  t.push_back(boundTo<double>(
      "uniqueness_fitness_ratio", test,
      "... and a distinct pose that passes with this share of the ICP fitness is a rival",
      [](Options& o) -> double& { return o.uniqueness.fitness_ratio; }, 0.0, 10.0));
  return t;
}

}  // namespace

const std::vector<Parameter<RegistrationOptions>>& registrationParameters() {
  static const std::vector<Entry> table = makeTable();
  return table;
}

std::string registrationOptionsProblem(const RegistrationOptions& options) {
  if (!(options.depth.depth_min < options.depth.depth_max))
    return "need depth_min < depth_max, got " + std::to_string(options.depth.depth_min) + " and " +
           std::to_string(options.depth.depth_max);
  return "";
}

}  // namespace cmhanet
