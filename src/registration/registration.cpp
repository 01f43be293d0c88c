#include "cmhanet/registration/registration.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/core/stopwatch.hpp"
#include "cmhanet/geometry/normals.hpp"
#include "cmhanet/geometry/planes.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"
#include "cmhanet/io/file_hash.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/registration/confidence.hpp"
#include "cmhanet/registration/front_end.hpp"
#include "cmhanet/registration/metrics.hpp"

namespace cmhanet {

namespace {

// A match end this close to its frame's dominant plane lies on it (the plane
// is found with 2 cm; depth noise at a few metres is about as much again).
constexpr double kOnPlaneDistance = 0.03;

PointCloud withNormals(PointCloud cloud, float radius, int threads) {
  cloud.normals = estimateNormals(cloud.points, radius, Eigen::Vector3f::Zero(), threads);
  return cloud;
}

void checkCloud(const PointCloud& cloud) {
  if (cloud.empty()) throw InputError("points", "cloud is empty");
  if (!cloud.points.allFinite()) throw InputError("points", "cloud contains NaN or infinite coordinates");
}

// Times a preparation's stages one after another into its timings.
class StageClock {
 public:
  explicit StageClock(std::vector<StageTiming>& into) : into_(into) {}
  void lap(const char* stage) {
    into_.push_back({stage, secondsSince(start_)});
    start_ = Clock::now();
  }

 private:
  std::vector<StageTiming>& into_;
  Clock::time_point start_ = Clock::now();
};

// The feature grid `coarse` with (describe: for FPFH) its normals and FPFH, and its
// dominant plane, into `prepared`.
void describeFeatureGrid(PreparedFrame& prepared, PointCloud coarse, bool describe, const RegistrationOptions& options,
                         StageClock& clock) {
  // Feature-grid normals only feed FPFH; the network brings its own features.
  prepared.coarse = describe
                        ? withNormals(std::move(coarse), options.normal_radius_factor * options.voxel, options.threads)
                        : std::move(coarse);
  clock.lap("normals");
  prepared.plane = dominantPlane(prepared.coarse.points);
  prepared.structure = prepared.plane ? offPlane(prepared.coarse.points, *prepared.plane) : prepared.coarse.points;
  clock.lap("planes");
  if (describe) {
    prepared.descriptors = computeFpfh(prepared.coarse, options.fpfh_radius_factor * options.voxel, options.threads);
    clock.lap("fpfh");
  }
}

// The confidence beside the model file; none when there is no file. One fitted
// for another model file is refused: its weights describe another network.
// `network`: the model as loaded (it has hashed its file already), or null.
std::shared_ptr<const ConfidenceModel> loadConfidence(const std::string& model_path,
                                                      const model::CmhanetModel* network) {
  if (model_path.empty()) return nullptr;
  const std::string path = ConfidenceModel::pathFor(model_path);
  if (!std::ifstream(path)) return nullptr;
  auto model = std::make_shared<const ConfidenceModel>(ConfidenceModel::load(path));
  if (const std::string hash = network ? network->hash() : fileHash(model_path); model->modelHash() != hash)
    throw InputError("confidence", path + " was fitted for model " + model->modelHash() + ", not for " + model_path +
                                       " (" + hash + "): fit it again (bench/research/fit_confidence.py)");
  return model;
}

}  // namespace

Registrar::Registrar(RegistrationOptions options) : options_(std::move(options)) {
  if (options_.method != "classical" && options_.method != "cmhanet")
    throw InputError("method", "expected classical or cmhanet, got '" + options_.method + "'");
  if (options_.icp_distances.empty()) options_.icp_distances = {2.0 * options_.icp_voxel, 0.8 * options_.icp_voxel};
  if (!(options_.voxel > 0.f)) throw InputError("voxel", "must be > 0");
  if (!(options_.icp_voxel > 0.f)) throw InputError("icp_voxel", "must be > 0");
  // OpenMP takes the thread count as given: -5 asks libgomp for gigabytes.
  if (options_.threads < 1 || options_.threads > 256)
    throw InputError("threads", "must be in [1, 256], got " + std::to_string(options_.threads));
  // The agreement bits cost the square of max_matches: a negative count asks for gigabytes.
  const ConsensusOptions& c = options_.consensus;
  if (c.max_matches < 3 || c.max_matches > 100000)
    throw InputError("lgr_consensus_matches", "needs a value in [3, 100000], got " + std::to_string(c.max_matches));
  if (c.seeds < 0 || c.set_size < 2 || !(c.length_threshold > 0.0))
    throw InputError("lgr_consensus_seeds", "needs seeds >= 0, set_size >= 2 and length_threshold > 0");
  const UniquenessOptions& u = options_.uniqueness;
  if (!(u.probe_deg >= 0.0 && u.probe_deg <= 90.0))
    throw InputError("uniqueness_probe_deg", "needs a value in [0, 90] (degrees)");
  if (!(u.probe_m >= 0.0)) throw InputError("uniqueness_probe_m", "needs a value >= 0 (metres)");
  if (!(u.fitness_ratio >= 0.0)) throw InputError("uniqueness_fitness_ratio", "needs a value >= 0");
  if (!(u.distinct_deg >= 0.0) || !(u.distinct_m >= 0.0))
    throw InputError("uniqueness distinct_deg/distinct_m", "need values >= 0");
  if (!(options_.depth.depth_min >= 0.f) || !(options_.depth.depth_max > options_.depth.depth_min))
    throw InputError("depth_min/depth_max", "need 0 <= depth_min < depth_max");
  front_end_ = makeFrontEnd(options_);  // throws when the method or its model file is wrong
  if (options_.estimator == Estimator::Auto) options_.estimator = front_end_->defaultEstimator();
  acceptance_radius_ = front_end_->acceptanceRadius(acceptance_radius_);
  confidence_ = loadConfidence(options_.model_path, front_end_->network());
  // The recovery chain: a network answer that is rejected (or, with cross_check,
  // every one) goes on to the classical front end.
  if (front_end_->kind() == FrontEnd::Network && options_.classical_fallback) {
    RegistrationOptions classical = options_;
    classical.method = "classical";
    classical.model_path.clear();
    classical.estimator = Estimator::Ransac;
    auto child = std::make_shared<Registrar>(classical);
    child->confidence_ = confidence_;
    fallback_ = std::move(child);
  }
}

const model::CmhanetModel* Registrar::network() const { return front_end_->network(); }

Registrar::~Registrar() = default;

PreparedFrame Registrar::prepare(const PointCloud& cloud) const {
  if (!front_end_->registersClouds())
    throw InputError("method", options_.method + " registers RGB-D frames (it needs the colour image), not clouds");
  return prepareGeometry(cloud, true);
}

PreparedFrame Registrar::prepareGeometry(const PointCloud& cloud, bool describe) const {
  checkCloud(cloud);
  PreparedFrame prepared;
  StageClock clock(prepared.timings);
  // The ICP grid is finer than the feature grid: subsample the full cloud once
  // onto it, then the (much smaller) result onto the feature grid.
  const bool fine_first = options_.refine_icp && options_.icp_voxel < options_.voxel;
  PointCloud fine = options_.refine_icp ? voxelDownsample(cloud, options_.icp_voxel) : PointCloud{};
  PointCloud coarse = voxelDownsample(fine_first ? fine : cloud, options_.voxel);
  clock.lap("voxel");
  if (options_.refine_icp)
    prepared.fine = withNormals(std::move(fine), options_.normal_radius_factor * options_.icp_voxel, options_.threads);
  describeFeatureGrid(prepared, std::move(coarse), describe, options_, clock);
  return prepared;
}

PreparedFrame Registrar::prepareFromIcpCloud(const PointCloud& fine) const {
  // Gridding the ICP cloud again would move a few of its voxel means across a
  // voxel's edge (float rounding), and FPFH + RANSAC at low overlap turns so
  // small a change into another answer: the fallback would disagree with the
  // classical front end run on the same frames.
  checkCloud(fine);
  PreparedFrame prepared;
  StageClock clock(prepared.timings);
  PointCloud coarse = voxelDownsample(fine, options_.voxel);
  clock.lap("voxel");
  if (options_.refine_icp) prepared.fine = fine;
  describeFeatureGrid(prepared, std::move(coarse), true, options_, clock);
  return prepared;
}

PreparedFrame Registrar::prepare(const RgbdFrame& frame) const {
  auto start = Clock::now();
  PointCloud cloud = depthToPoints(frame, options_.depth);
  const double points_seconds = secondsSince(start);
  PreparedFrame prepared = prepareGeometry(cloud, front_end_->describesGeometry());
  prepared.timings.insert(prepared.timings.begin(), {"points", points_seconds});
  front_end_->describe(frame, cloud.points, options_.depth, prepared);
  return prepared;
}

double PreparedFrame::prepareSeconds() const { return totalSeconds(timings); }

std::shared_ptr<const PreparedFrame> Registrar::forStorage(const std::shared_ptr<const PreparedFrame>& frame) const {
  return front_end_->forStorage(frame);
}

Correspondences Registrar::matches(const PreparedFrame& source, const PreparedFrame& target) const {
  return front_end_->match(source, target);
}

RansacOptions Registrar::ransacOptions() const {
  RansacOptions ransac_options;
  ransac_options.inlier_threshold = inlierThreshold();
  ransac_options.threads = options_.threads;
  ransac_options.plane_vote = front_end_->ransacPlaneVote(options_.plane_vote);
  return ransac_options;
}

LgrOptions Registrar::lgrOptions() const {
  LgrOptions lgr;
  lgr.acceptance_radius = acceptance_radius_;
  lgr.plane_vote = options_.plane_vote;
  lgr.consensus = options_.consensus;
  lgr.threads = options_.threads;
  return lgr;
}

// The grids are floats: the thresholds are the double of the float a user set.
double Registrar::inlierThreshold() const { return 1.5 * options_.voxel; }

EstimateResult Registrar::estimate(const PreparedFrame& source, const PreparedFrame& target,
                                   const Correspondences& correspondences) const {
  switch (options_.estimator) {
    case Estimator::Auto:  // the constructor chose one
    case Estimator::Ransac:
      return ransac(correspondences, ransacOptions());
    case Estimator::Lgr:
      return localToGlobal(correspondences, lgrOptions());
    case Estimator::WeightedSvd: {
      EstimateResult result;
      if (const auto T = weightedSvd(correspondences)) {
        result.T_target_source = *T;
        result.inliers = inlierIndices(correspondences, *T, inlierThreshold());
        result.valid = true;
      }
      return result;
    }
  }
  return {};
}

RegistrationResult Registrar::unregistered(const PreparedFrame& source, const PreparedFrame& target) const {
  RegistrationResult result;
  result.front_end = front_end_->kind();
  if (confidence_) result.confidence = 0.0;  // until a pose is judged
  if (source.coarse.empty() || target.coarse.empty())
    result.message = "empty frame: nothing to register";
  else
    result.message = front_end_->unmatchable(source, target);
  return result;
}

RegistrationResult Registrar::align(const PreparedFrame& source, const PreparedFrame& target,
                                    const Eigen::Matrix4d* initial_guess) const {
  return align(source, target, initial_guess, options_.cross_check);
}

RegistrationResult Registrar::align(const PreparedFrame& source, const PreparedFrame& target,
                                    const Eigen::Matrix4d* initial_guess, bool cross_check,
                                    const UniquenessWaiver* waiver) const {
  RegistrationResult result = unregistered(source, target);
  if (!result.message.empty()) return result;

  auto start = Clock::now();
  result.correspondences = matches(source, target);
  result.timings.push_back({"match", secondsSince(start)});

  markPlaneMatches(source, target, result.correspondences);
  start = Clock::now();
  const EstimateResult estimate = this->estimate(source, target, result.correspondences);
  result.timings.push_back({toString(options_.estimator), secondsSince(start)});

  const bool from_guess = !estimate.valid && initial_guess;
  if (from_guess) {
    EstimateResult guess;  // ICP starts from the caller's pose
    guess.T_target_source = *initial_guess;
    guess.inliers = estimate.inliers;
    judgeEstimate(source, target, guess, result, "ok (ICP from the initial guess)", waiver);
  } else if (estimate.valid) {
    judgeEstimate(source, target, estimate, result, "ok", waiver);
  } else {
    result.rejection = Rejection::NoConsensus;
    result.message =
        "estimator found no consensus among " + std::to_string(result.correspondences.size()) + " correspondences";
  }
  // The network's answer is rejected or missing: the classical front end may still register the frames.
  if (fallback_ && (!result.success || cross_check))
    return alignWithFallback(source, target, initial_guess, std::move(result), waiver);
  return result;
}

void Registrar::judgeEstimate(const PreparedFrame& source, const PreparedFrame& target, const EstimateResult& estimate,
                              RegistrationResult& result, const std::string& accepted,
                              const UniquenessWaiver* waiver) const {
  result.T_target_source = estimate.T_target_source;
  result.inlier_indices = estimate.inliers;
  judge(source, target, result, accepted);
  checkUniqueness(source, target, result, waiver);
}

void Registrar::markPlaneMatches(const PreparedFrame& source, const PreparedFrame& target,
                                 Correspondences& correspondences) {
  if (!source.plane || !target.plane) return;
  // A match of the one frame's dominant plane to the other's supports any pose
  // that lays the planes on each other (a floor turned about its normal); the
  // estimator may count it for less (LgrOptions::plane_vote).
  const auto on = [](const Plane& plane, const Eigen::Vector3f& p) {
    return std::abs(plane.normal.dot(p.cast<double>() - plane.centroid)) < kOnPlaneDistance;
  };
  for (auto& c : correspondences) c.on_planes = on(*source.plane, c.source) && on(*target.plane, c.target);
}

RegistrationResult Registrar::refine(const PreparedFrame& source, const PreparedFrame& target,
                                     const Eigen::Matrix4d& T_target_source) const {
  RegistrationResult result = unregistered(source, target);
  if (!result.message.empty()) return result;
  const auto start = Clock::now();
  result.correspondences = matches(source, target);
  result.timings.push_back({"match", secondsSince(start)});
  result.T_target_source = T_target_source;
  result.inlier_indices = inlierIndices(result.correspondences, T_target_source, inlierThreshold());
  judge(source, target, result, "ok (refined from the given transform)");
  return result;
}

RegistrationResult Registrar::alignWithFallback(const PreparedFrame& source, const PreparedFrame& target,
                                                const Eigen::Matrix4d* initial_guess, RegistrationResult network,
                                                const UniquenessWaiver* waiver) const {
  if (source.fine.empty() || target.fine.empty()) return network;
  std::vector<StageTiming> timings = network.timings;
  const auto append = [&](const std::vector<StageTiming>& from) {
    for (const auto& timing : from) timings.push_back({"fallback " + timing.stage, timing.seconds});
  };
  // The ICP clouds (2.5 cm) hold everything the classical front end needs: its
  // 5 cm grid, normals and FPFH are built from them the first time they are
  // needed (and timed then), and kept with the frame.
  const auto classicalOf = [&](const PreparedFrame& frame) {
    std::lock_guard<std::mutex> lock(frame.fallback_cache->mutex);
    if (!frame.fallback_cache->frame) {
      frame.fallback_cache->frame = std::make_shared<const PreparedFrame>(fallback_->prepareFromIcpCloud(frame.fine));
      append(frame.fallback_cache->frame->timings);
    }
    return frame.fallback_cache->frame;
  };
  const std::shared_ptr<const PreparedFrame> s = classicalOf(source);
  const std::shared_ptr<const PreparedFrame> t = classicalOf(target);
  RegistrationResult classical = fallback_->align(*s, *t, initial_guess, false, waiver);
  append(classical.timings);
  // One of the two answers, labelled, with every stage both took.
  const auto keep = [&](bool take_classical, FrontEnd classical_label, std::string message) {
    RegistrationResult kept = take_classical ? std::move(classical) : std::move(network);
    kept.front_end = take_classical ? classical_label : FrontEnd::Network;
    kept.message = std::move(message);
    kept.timings = timings;
    return kept;
  };
  const auto which = [](bool take_classical) { return std::string(take_classical ? "classical" : "network"); };
  if (network.success) {  // cross_check: both answered; the better evidence stands
    const bool classical_better = classical.success && evidence(classical) > evidence(network);
    return keep(classical_better, FrontEnd::ClassicalCrossCheck,
                classical.success ? "ok (both front ends passed; kept the " + which(classical_better) +
                                        " result (colours agree better, free space holds))"
                                  : "ok (the classical cross-check was " + classical.message + ")");
  }
  if (!classical.success) {
    // Both rejected: keep the transform that explains the larger share of its own
    // front end's matches, so a caller that looks past `success` gets the likelier
    // answer, and say which one it is. On the training scenes' pairs both front
    // ends reject, this keeps more right answers than the larger overlap, ICP
    // fitness or residual, or always the network's (bench/research/fit_success.py).
    const bool classical_better = classical.inlier_ratio > network.inlier_ratio;
    return keep(classical_better, FrontEnd::ClassicalFallback,
                "rejected by both front ends; kept the " + which(classical_better) +
                    " result (the better supported): network " + network.message + "; classical " + classical.message);
  }
  return keep(true, FrontEnd::ClassicalFallback,
              "ok (classical fallback; the network's result was " + network.message + ")");
}

RegistrationResult Registrar::align(const RgbdFrame& source, const RgbdFrame& target) const {
  const PreparedFrame s = prepare(source);
  const PreparedFrame t = prepare(target);
  RegistrationResult result = align(s, t);
  std::vector<StageTiming> timings;
  accumulateTimings(timings, s.timings);
  accumulateTimings(timings, t.timings);
  accumulateTimings(timings, result.timings);
  result.timings = std::move(timings);
  return result;
}

}  // namespace cmhanet
