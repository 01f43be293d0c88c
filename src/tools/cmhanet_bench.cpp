// cmhanet_bench: registers every pair of a pairs file (or a 3DMatch gt.log)
// and prints RR, tight RR, median errors and time per overlap band.
#include <Eigen/Geometry>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>

#include "arguments.hpp"
#include "bench_table.hpp"
#include "cmhanet/core/errors.hpp"
#include "cmhanet/core/stopwatch.hpp"
#include "cmhanet/geometry/planes.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/registration/confidence.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "cmhanet/tracking/dense_tracker.hpp"
#include "frame_source.hpp"
#include "stage_medians.hpp"

using namespace cmhanet;

namespace {

const std::string kUsage =
    std::string(
        "usage: cmhanet_bench --frames DIR --pairs FILE [--method M] [--json OUT] [--limit N] [--verbose] [options]\n"
        "FILE: pairs file ('i j overlap T00..T33', T = T_j_i) or a 3DMatch gt.log (fragments).\n"
        "--verbose prints one line per pair (errors against ground truth) before the table.\n"
        "--dense registers with the frame-rate depth-image tracker from identity instead (small motions only).\n"
        "--perturb-deg A --perturb-m D: no front end; each pair is refined and judged from the ground truth\n"
        "  moved by a random rotation of up to A degrees and translation of up to D metres (seed --seed S):\n"
        "  the hard negatives (and positives) bench/research/fit_success.py fits the success test on.\n"
        "--perturb-plane: the rotation turns about the normal of the target's dominant plane (through its\n"
        "  centroid) and the translation lies in that plane: a floor or wall slid onto itself.\n"
        "Time per pair = preparing both frames + matching + estimation + ICP, from decoded images.\n\n") +
    tools::registrationUsage();

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void progress(size_t done, size_t total, const tools::PairRecord& last) {
  const int width = 30;
  const int filled = static_cast<int>(width * done / std::max<size_t>(total, 1));
  std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << done << "/" << total
            << "  " << last.i << "->" << last.j << (last.success ? " ok  " : " FAIL") << std::flush;
  if (done == total) std::cerr << "\n";
}

void printRecord(std::ostream& out, const tools::PairRecord& r, const std::string& message) {
  out << std::fixed << std::setprecision(3) << "frame " << r.i << " -> " << r.j << "  overlap " << r.overlap
      << "  rotation error " << std::setprecision(2) << r.rre_deg << " deg  translation error " << std::setprecision(3)
      << r.rte_m << " m  " << (r.success ? "registered" : "NOT registered") << "  (registrar: " << message << ", "
      << std::setprecision(0) << 1000.0 * r.time_s << " ms)\n";
}

// --dense: the frame-rate tracker from identity (no global front end): what a
// pair costs and how far it reaches without a motion prior.
RegistrationResult denseRegistration(const RgbdFrame* source, const RgbdFrame* target,
                                     std::vector<StageTiming>& source_timings,
                                     std::vector<StageTiming>& target_timings) {
  if (!source || !target) throw InputError("dense", "needs RGB-D frames, not fragments");
  auto start = Clock::now();
  const auto s = buildDepthPyramid(*source);
  source_timings.push_back({"pyramid", secondsSince(start)});
  start = Clock::now();
  const auto t = buildDepthPyramid(*target);
  target_timings.push_back({"pyramid", secondsSince(start)});
  start = Clock::now();
  const DenseTrackResult d = denseTrack(s, t, Eigen::Matrix4d::Identity());
  RegistrationResult r;
  r.timings.push_back({"track", secondsSince(start)});
  r.T_target_source = d.T_target_source;
  r.success = d.success;
  r.message = d.message;
  r.fitness = d.inlier_fraction;
  r.rmse = d.rmse;
  r.conditioning = d.conditioning;
  r.covariance = d.covariance;
  return r;
}

// A rigid motion with a uniformly random axis and direction, rotation angle in
// [0, max_deg] and translation length in [0, max_m].
Eigen::Matrix4d randomMotion(std::mt19937& random, double max_deg, double max_m) {
  std::normal_distribution<double> gaussian;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(gaussian(random), gaussian(random), gaussian(random)).normalized();
  const Eigen::Vector3d direction = Eigen::Vector3d(gaussian(random), gaussian(random), gaussian(random)).normalized();
  Eigen::Matrix4d motion = Eigen::Matrix4d::Identity();
  motion.topLeftCorner<3, 3>() = Eigen::AngleAxisd(unit(random) * max_deg * M_PI / 180.0, axis).toRotationMatrix();
  motion.topRightCorner<3, 1>() = unit(random) * max_m * direction;
  return motion;
}

// A turn about the normal of the dominant plane of `target` (through its
// centroid) by up to max_deg either way, then a shift of up to max_m within it.
Eigen::Matrix4d randomSlide(std::mt19937& random, const Points& target, double max_deg, double max_m) {
  const auto plane = dominantPlane(target);
  if (!plane) return randomMotion(random, max_deg, max_m);
  std::uniform_real_distribution<double> symmetric(-1.0, 1.0), unit(0.0, 1.0);
  const Eigen::Vector3d n = plane->normal;
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  const double heading = unit(random) * 2.0 * M_PI;
  Eigen::Matrix4d slide = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(symmetric(random) * max_deg * M_PI / 180.0, n).toRotationMatrix();
  slide.topLeftCorner<3, 3>() = R;
  slide.topRightCorner<3, 1>() =
      plane->centroid - R * plane->centroid + unit(random) * max_m * (std::cos(heading) * u + std::sin(heading) * v);
  return slide;
}

}  // namespace

int main(int argc, char** argv) {
  const tools::Arguments args(argc, argv, kUsage,
                              tools::merged({"frames", "pairs", "json", "limit", "perturb-deg", "perturb-m", "seed"},
                                            tools::kRegistrationOptions),
                              tools::merged({"verbose", "dense", "perturb-plane"}, tools::kRegistrationSwitches));
  return tools::runGuarded([&] {
    const Registrar registrar(tools::registrationOptions(args));
    const bool dense = args.has("dense");
    const bool perturbed = args.has("perturb-deg") || args.has("perturb-m");
    std::mt19937 random(static_cast<unsigned>(args.integer("seed", 1)));
    const double perturb_deg = args.number("perturb-deg", 0.0, 0.0, 180.0);
    const double perturb_m = args.number("perturb-m", 0.0, 0.0, 10.0);
    const std::string pairs_path = args.required("pairs");
    auto pairs = endsWith(pairs_path, ".log") ? readGtLog(pairs_path) : readPairsFile(pairs_path);
    if (args.has("limit")) pairs.resize(std::min<size_t>(pairs.size(), args.integer("limit", 0, 1)));
    if (pairs.empty()) throw InputError("pairs", "no pairs in '" + pairs_path + "'");
    auto source = tools::FrameSource::open(args.required("frames"), registrar.options().depth);

    std::vector<tools::PairRecord> records;
    tools::StageMedians stages;
    for (const auto& pair : pairs) {
      source->keepOnly({pair.i, pair.j});
      source->load(pair.i);
      source->load(pair.j);
      tools::PairRecord record;
      record.i = pair.i;
      record.j = pair.j;
      record.overlap = pair.overlap >= 0.0 ? pair.overlap
                                           : overlapRatio(gridSubsample(source->points(pair.i), 0.05f),
                                                          gridSubsample(source->points(pair.j), 0.05f), pair.T_j_i);
      const auto start = Clock::now();
      PreparedFrame s, t;
      RegistrationResult result;
      if (dense) {
        result = denseRegistration(source->rgbd(pair.i), source->rgbd(pair.j), s.timings, t.timings);
      } else {
        s = source->prepare(pair.i, registrar);
        t = source->prepare(pair.j, registrar);
        if (perturbed) {
          const Eigen::Matrix4d motion = args.has("perturb-plane")
                                             ? randomSlide(random, t.coarse.points, perturb_deg, perturb_m)
                                             : randomMotion(random, perturb_deg, perturb_m);
          result = registrar.refine(s, t, motion * pair.T_j_i);
        } else {
          result = registrar.align(s, t);
        }
      }
      record.time_s = secondsSince(start);
      stages.addFrame(s.timings);
      stages.addFrame(t.timings);
      stages.addPair(result.timings);
      record.rre_deg = rotationErrorDeg(result.T_target_source, pair.T_j_i);
      record.rte_m = translationErrorM(result.T_target_source, pair.T_j_i);
      record.success = isRegistered(result.T_target_source, pair.T_j_i);
      record.tight = isTightlyRegistered(result.T_target_source, pair.T_j_i);
      record.claimed_success = result.success;
      record.inliers = result.inliers;
      record.inlier_ratio = result.inlier_ratio;
      record.estimated_overlap = result.overlap;
      record.fitness = result.fitness;
      record.rmse = result.rmse;
      record.conditioning = result.conditioning;
      record.free_space = result.free_space;
      record.structure_overlap = result.structure_overlap;
      record.colour_agreement = result.colour_agreement;
      record.rival_fitness_ratio = result.rival_fitness_ratio;
      record.confidence = result.confidence;
      record.confident = registrar.confidence() && result.confidence >= registrar.confidence()->minConfidence();
      record.T_target_source = result.T_target_source;
      record.front_end = dense ? "dense" : toString(result.front_end);
      record.classical_after_network = classicalAfterNetwork(result.front_end);
      record.rejection = dense ? (result.success ? "none" : "lost") : toString(result.rejection);
      record.correspondences = static_cast<int>(result.correspondences.size());
      record.true_inlier_ratio = inlierRatio(result.correspondences, pair.T_j_i, 0.1);
      records.push_back(record);
      if (args.has("verbose")) printRecord(std::cout, record, result.message);
      progress(records.size(), pairs.size(), record);
    }
    const auto bands = tools::summarise(records);
    const std::string method =
        perturbed ? registrar.options().method + " success test on the ground truth perturbed by up to " +
                        (std::ostringstream() << perturb_deg).str() + " deg / " +
                        (std::ostringstream() << perturb_m).str() + " m + icp"
        : dense ? "dense depth-image tracker (from identity)"
                : registrar.options().method + "/" + toString(registrar.options().estimator) +
                      (registrar.options().refine_icp ? "+icp" : "") +
                      (registrar.network() && registrar.options().classical_fallback ? "+classical fallback" : "");
    tools::printTable(std::cout, method, bands);
    stages.print(std::cout);
    if (args.has("json")) {
      std::ofstream out(args.text("json", ""));
      if (!out) throw InputError("json", "cannot write '" + args.text("json", "") + "'");
      nlohmann::json json = tools::toJson(method, records, bands);
      json["stage_median_ms"] = stages.toJson();
      out << json.dump(1) << "\n";
    }
    return 0;
  });
}
