#include "arguments.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "cmhanet/errors.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "shipped_model.hpp"

namespace cmhanet::tools {

std::string registrationUsage() {
  // Defaults come from RegistrationOptions itself, so the help cannot drift from the code.
  const RegistrationOptions d;
  std::ostringstream out;
  out << "Registration options:\n"
      << "  --method M        classical (FPFH + RANSAC + ICP; default) or cmhanet (network + LGR + ICP)\n"
      << "  --model FILE      CMHANet TorchScript model (default: the shipped models/cmhanet.pt)\n"
      << "  --device D        cpu (default) or cuda, for the model\n"
      << "  --estimator E     ransac (classical default), lgr (cmhanet default), svd\n"
      << "  --plane-vote W    lgr: what a match of dominant plane to dominant plane counts for (default "
      << d.lgr.plane_vote << ")\n"
      << "  --lgr-refine-radius R\n"
      << "                    lgr: the refinement's inlier radius shrinks to R (default " << d.lgr.refinement_radius
      << ": stays at the model's acceptance radius)\n"
      << "  --lgr-refine-candidates\n"
      << "                    lgr: refine every group's pose over its inliers before ranking them\n"
      << "                    (default: only the winner is refined)\n"
      << "  --lgr-consensus-seeds N\n"
      << "                    lgr: up to N more candidates, each from a set of matches that agree on their\n"
      << "                    lengths (default " << d.lgr.consensus.seeds << "; 0: none)\n"
      << "  --lgr-consensus-matches N\n"
      << "                    lgr: those sets come from the N most confident matches (default "
      << d.lgr.consensus.max_matches << ")\n"
      << "  --lgr-hypotheses N\n"
      << "                    lgr: when its best pose fails the success test, judge up to N - 1 distinct\n"
      << "                    runners-up before any fallback (default " << d.lgr.hypotheses << ")\n"
      << "  --hypothesis-min-overlap O\n"
      << "                    a runner-up is judged only if it lays this share of the source on the target\n"
      << "                    before ICP (default " << d.hypothesis_min_overlap << ")\n"
      << "  --voxel V         feature voxel in metres (default " << d.voxel << ")\n"
      << "  --icp-voxel V     ICP voxel in metres (default " << d.icp_voxel << ")\n"
      << "  --icp-distances D1,D2,...\n"
      << "                    ICP passes, coarse to fine: each pass's correspondence distance in metres\n"
      << "                    (default 2 x and 0.8 x the ICP voxel)\n"
      << "  --icp-anchor-weight W\n"
      << "                    cmhanet: the network's matches pull ICP too, at this share against the geometry\n"
      << "                    (default " << d.icp_anchor_weight << "; 0: point-to-plane alone)\n"
      << "  --icp-degeneracy R\n"
      << "                    ICP takes no step along a motion whose eigenvalue is below R x the largest\n"
      << "                    (default " << d.icp.degeneracy_ratio << ": every motion steps)\n"
      << "  --ransac-score S  classical: RANSAC ranks its models by geometry (the share of the source grid laid\n"
      << "                    on the target) or matches (how many correspondences agree; default "
      << ransacScoreName(d.ransac.geometric_score) << ")\n"
      << "  --ransac-free-space-penalty L\n"
      << "                    classical, geometry score: a source point put in front of what the target saw\n"
      << "                    costs L fitting points (default " << d.ransac.free_space_penalty << ")\n"
      << "  --depth-min Z     nearest valid depth in metres (default " << d.depth.depth_min << ")\n"
      << "  --depth-max Z     farthest valid depth in metres (default " << d.depth.depth_max << ")\n"
      << "  --threads N       worker threads (default " << d.threads << ")\n"
      << "  --min-inliers N, --min-inlier-ratio R, --min-overlap O, --min-fitness F, --max-rmse M,\n"
      << "  --max-free-space S, --min-structure-overlap O, --min-colour-agreement C\n"
      << "                    the success test, the same for both front ends (default " << d.min_inliers << ", "
      << d.min_inlier_ratio << ", " << d.min_overlap << ", " << d.min_fitness << ", " << d.max_rmse << ", "
      << d.max_free_space << ", " << d.min_structure_overlap << ", " << d.min_colour_agreement << ")\n"
      << "  --no-icp          skip point-to-plane ICP refinement\n"
      << "  --no-fallback     cmhanet: no classical retry when the network's result is rejected\n"
      << "  --second-opinion  cmhanet with lgr: when LGR's pose is rejected, RANSAC over the same matches tries\n"
      << "                    before any fallback (off by default)\n"
      << "  --refined-second-opinion\n"
      << "                    cmhanet with lgr: when LGR's pose is rejected, LGR with refined candidates\n"
      << "                    (--lgr-refine-candidates) over the same matches tries before any fallback (off)\n"
      << "  --rotated-looks A cmhanet: when the network's answer is rejected, encode the source again turned\n"
      << "                    +-A degrees about its camera's x and y axes and judge each look before any\n"
      << "                    fallback; a look that passes and that both frames, encoded again turned half\n"
      << "                    its answer each way, find again becomes the estimate, never claimed, and the\n"
      << "                    fallback runs after it (default " << d.rotated_looks_deg << "; 0: off)\n"
      << "  --cross-check     cmhanet: the classical front end runs on every pair; when both pass, the better\n"
      << "                    evidence (colour agreement less 10 x free space) stands\n"
      << "  --no-uniqueness   claim a pose that passes even when ICP started nearby finds a distinct one that\n"
      << "                    passes as well (the uniqueness check is on by default)\n"
      << "  --uniqueness-probe-deg A, --uniqueness-probe-m D, --uniqueness-fitness-ratio R\n"
      << "                    the check restarts ICP from the pose turned +-A degrees about each axis and moved\n"
      << "                    +-D metres along each; a distinct pose (> " << d.uniqueness.distinct_deg << " deg or > "
      << d.uniqueness.distinct_m << " m away) that passes with\n"
      << "                    at least R x the ICP fitness makes the result ambiguous (default "
      << d.uniqueness.probe_deg << ", " << d.uniqueness.probe_m << ", " << d.uniqueness.fitness_ratio << ")\n"
      << "  --no-mutual       one-way descriptor matches instead of mutual ones\n";
  return out.str();
}

const std::set<std::string> kRegistrationOptions{"method",
                                                 "estimator",
                                                 "voxel",
                                                 "icp-voxel",
                                                 "depth-min",
                                                 "depth-max",
                                                 "threads",
                                                 "model",
                                                 "device",
                                                 "min-inliers",
                                                 "min-overlap",
                                                 "min-inlier-ratio",
                                                 "min-fitness",
                                                 "max-rmse",
                                                 "max-free-space",
                                                 "min-structure-overlap",
                                                 "min-colour-agreement",
                                                 "plane-vote",
                                                 "icp-distances",
                                                 "lgr-refine-radius",
                                                 "lgr-hypotheses",
                                                 "hypothesis-min-overlap",
                                                 "lgr-consensus-seeds",
                                                 "lgr-consensus-matches",
                                                 "icp-anchor-weight",
                                                 "icp-degeneracy",
                                                 "uniqueness-probe-deg",
                                                 "uniqueness-probe-m",
                                                 "uniqueness-fitness-ratio",
                                                 "ransac-score",
                                                 "ransac-free-space-penalty",
                                                 "rotated-looks"};
const std::set<std::string> kRegistrationSwitches{
    "no-icp",        "no-mutual",      "no-fallback",           "cross-check",
    "no-uniqueness", "second-opinion", "lgr-refine-candidates", "refined-second-opinion"};

int runGuarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
  } catch (const model::ModelError& e) {
    std::cerr << "error: " << e.what() << "\n";
  } catch (const std::exception& e) {  // a library's own (OpenCV, PCL, libtorch): still a message and a status
    std::cerr << "error: " << e.what() << "\n";
  }
  return 2;
}

std::ofstream openOutput(const std::string& path, const std::string& option) {
  std::ofstream out(path);
  if (!out) throw InputError("--" + option, "cannot write '" + path + "'");
  return out;
}

void writeText(const std::string& path, const std::string& text, const std::string& option) {
  std::ofstream out = openOutput(path, option);
  out << text;
  out.close();
  if (!out) throw InputError("--" + option, "writing '" + path + "' failed");
}

std::set<std::string> merged(std::set<std::string> a, const std::set<std::string>& b) {
  a.insert(b.begin(), b.end());
  return a;
}

Arguments::Arguments(int argc, char** argv, const std::string& usage, const std::set<std::string>& options,
                     const std::set<std::string>& switches)
    : usage_(usage), declared_(merged(options, switches)) {
  for (int k = 1; k < argc; ++k) {
    const std::string word = argv[k];
    if (word == "--help" || word == "-h") {
      std::cout << usage_;
      std::exit(0);
    }
    if (word.rfind("--", 0) != 0) fail("unexpected argument '" + word + "'");
    const std::string name = word.substr(2);
    if (switches.count(name)) {
      values_[name] = "1";
    } else if (options.count(name)) {
      if (k + 1 >= argc) fail("--" + name + " needs a value");
      values_[name] = argv[++k];
    } else {
      fail("unknown option --" + name);
    }
  }
}

void Arguments::fail(const std::string& message) const {
  std::cerr << "error: " << message << "\n\n" << usage_;
  std::exit(2);
}

bool Arguments::has(const std::string& name) const {
  if (!declared_.count(name)) throw std::logic_error("the tool reads --" + name + ", which its parser does not accept");
  return values_.count(name) > 0;
}

std::string Arguments::text(const std::string& name, const std::string& fallback) const {
  return has(name) ? values_.at(name) : fallback;
}

std::string Arguments::required(const std::string& name) const {
  if (!has(name)) fail("--" + name + " is required");
  return values_.at(name);
}

namespace {

std::string range(double min, double max) {
  std::ostringstream out;
  out << std::setprecision(12) << "[" << min << ", " << max << "]";
  return out.str();
}

}  // namespace

double Arguments::number(const std::string& name, double fallback, double min, double max) const {
  return has(name) ? numberFrom("--" + name, values_.at(name), min, max) : fallback;
}

double Arguments::numberFrom(const std::string& what, const std::string& word, double min, double max) const {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(word.c_str(), &end);
  if (word.empty() || end != word.c_str() + word.size() || errno == ERANGE || !std::isfinite(value))
    fail(what + " expects a number, got '" + word + "'");
  if (value < min || value > max) fail(what + " must be in " + range(min, max) + ", got " + word);
  return value;
}

std::vector<std::string> Arguments::list(const std::string& name) const {
  std::vector<std::string> items;
  std::stringstream words(required(name));
  for (std::string word; std::getline(words, word, ',');) items.push_back(word);
  if (items.empty()) fail("--" + name + " expects a comma-separated list");
  return items;
}

std::vector<double> Arguments::numbers(const std::string& name, const std::vector<double>& fallback, double min,
                                       double max, size_t max_count) const {
  if (!has(name)) return fallback;
  const std::vector<std::string> words = list(name);
  if (words.size() > max_count)
    fail("--" + name + " takes at most " + std::to_string(max_count) + " values, got " + std::to_string(words.size()));
  std::vector<double> values;
  for (const std::string& word : words) values.push_back(numberFrom("--" + name, word, min, max));
  return values;
}

int Arguments::integerFrom(const std::string& what, const std::string& word, int min, int max) const {
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(word.c_str(), &end, 10);
  if (word.empty() || end != word.c_str() + word.size() || errno == ERANGE)
    fail(what + " expects a whole number, got '" + word + "'");
  if (value < min || value > max) fail(what + " must be in " + range(min, max) + ", got " + word);
  return static_cast<int>(value);
}

int Arguments::integer(const std::string& name, int fallback, int min, int max) const {
  return has(name) ? integerFrom("--" + name, values_.at(name), min, max) : fallback;
}

RegistrationOptions registrationOptions(const Arguments& args) {
  RegistrationOptions o;
  o.method = args.text("method", o.method);
  o.model_path = args.text("model", shippedModelPath());
  o.device = args.text("device", o.device);
  const Estimator fallback = o.method == "cmhanet" ? Estimator::Lgr : o.estimator;
  o.estimator = estimatorFromString(args.text("estimator", toString(fallback)));
  setVoxelSizes(o, static_cast<float>(args.number("voxel", o.voxel, 0.001, 1.0)),
                static_cast<float>(args.number("icp-voxel", o.icp_voxel, 0.001, 1.0)));
  o.depth.depth_min = static_cast<float>(args.number("depth-min", o.depth.depth_min, 0.0, 100.0));
  o.depth.depth_max = static_cast<float>(args.number("depth-max", o.depth.depth_max, o.depth.depth_min, 100.0));
  o.threads = args.integer("threads", o.threads, 1, 256);
  o.min_inliers = args.integer("min-inliers", o.min_inliers, 0);
  o.min_inlier_ratio = args.number("min-inlier-ratio", o.min_inlier_ratio, 0.0, 1.0);
  o.min_overlap = args.number("min-overlap", o.min_overlap, 0.0, 1.0);
  o.min_fitness = args.number("min-fitness", o.min_fitness, 0.0, 1.0);
  o.max_rmse = args.number("max-rmse", o.max_rmse, 0.0, 1.0);
  o.max_free_space = args.number("max-free-space", o.max_free_space, 0.0, 1.0);
  o.min_structure_overlap = args.number("min-structure-overlap", o.min_structure_overlap, 0.0, 1.0);
  o.min_colour_agreement = args.number("min-colour-agreement", o.min_colour_agreement, -1.0, 1.0);
  o.lgr.plane_vote = args.number("plane-vote", o.lgr.plane_vote, 0.0, 1.0);
  o.lgr.refinement_radius = args.number("lgr-refine-radius", o.lgr.refinement_radius, 0.0, 1.0);
  o.lgr.hypotheses = args.integer("lgr-hypotheses", o.lgr.hypotheses, 1, 100);
  o.lgr.consensus.seeds = args.integer("lgr-consensus-seeds", o.lgr.consensus.seeds, 0, 10000);
  o.lgr.consensus.max_matches = args.integer("lgr-consensus-matches", o.lgr.consensus.max_matches, 3, 100000);
  o.lgr.refine_candidates = o.lgr.refine_candidates || args.has("lgr-refine-candidates");
  o.hypothesis_min_overlap = args.number("hypothesis-min-overlap", o.hypothesis_min_overlap, 0.0, 1.0);
  o.icp_distances = args.numbers("icp-distances", o.icp_distances, 0.001, 1.0);
  o.icp_anchor_weight = args.number("icp-anchor-weight", o.icp_anchor_weight, 0.0, 100.0);
  o.icp.degeneracy_ratio = args.number("icp-degeneracy", o.icp.degeneracy_ratio, 0.0, 1.0);
  o.ransac.geometric_score =
      geometricScoreFromString(args.text("ransac-score", ransacScoreName(o.ransac.geometric_score)));
  o.ransac.free_space_penalty = args.number("ransac-free-space-penalty", o.ransac.free_space_penalty, 0.0, 1000.0);
  o.refine_icp = !args.has("no-icp");
  o.mutual_filter = !args.has("no-mutual");
  o.classical_fallback = !args.has("no-fallback");
  o.ransac_second_opinion = args.has("second-opinion");
  o.refined_second_opinion = o.refined_second_opinion || args.has("refined-second-opinion");
  o.rotated_looks_deg = args.number("rotated-looks", o.rotated_looks_deg, 0.0, 180.0);
  o.cross_check = args.has("cross-check");
  o.uniqueness.enabled = !args.has("no-uniqueness");
  o.uniqueness.probe_deg = args.number("uniqueness-probe-deg", o.uniqueness.probe_deg, 0.0, 90.0);
  o.uniqueness.probe_m = args.number("uniqueness-probe-m", o.uniqueness.probe_m, 0.0, 2.0);
  o.uniqueness.fitness_ratio = args.number("uniqueness-fitness-ratio", o.uniqueness.fitness_ratio, 0.0, 10.0);
  return o;
}

}  // namespace cmhanet::tools
