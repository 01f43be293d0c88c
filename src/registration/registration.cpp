#include "cmhanet/registration.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "cmhanet/colour_agreement.hpp"
#include "cmhanet/errors.hpp"
#include "cmhanet/metrics.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/normals.hpp"
#include "cmhanet/planes.hpp"
#include "cmhanet/pose_probes.hpp"
#include "cmhanet/stopwatch.hpp"
#include "cmhanet/visibility.hpp"
#include "cmhanet/voxel_grid.hpp"

namespace cmhanet {

namespace {

// A match end this close to its frame's dominant plane lies on it (the plane
// is found with 2 cm; depth noise at a few metres is about as much again).
constexpr double kOnPlaneDistance = 0.03;

// How much one share of free-space violation counts against the colour
// agreement when answers that passed are compared (Registrar::evidence). On the
// training scenes (both front ends), colour - 10 x free space ranks every right
// answer above the same pair's ground truth slid along its dominant plane
// (bench/research/fit_runs.sh's slide runs); neither term does alone.
// Why: doc/decisions/model-lgr-runners-up.md
constexpr double kEvidenceFreeSpaceWeight = 10.0;

// The uniqueness check's first look at each start (Registrar::checkUniqueness):
// ICP's first pass, at most 15 iterations, with every 8th source point; a start
// that fits under 0.9 x the bar there (the accepted pose measured alike) is not
// looked at again. On the training scenes the sparse look makes the same claims
// as a denser one at a fraction of its cost.
// Why: doc/decisions/model-uniqueness-check.md
constexpr Eigen::Index kSparseProbeStride = 8;
constexpr int kSparseProbeIterations = 15;
constexpr double kSparseProbeGate = 0.9;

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

}  // namespace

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

Registrar::Registrar(RegistrationOptions options) : options_(std::move(options)) {
  if (options_.method != "classical" && options_.method != "cmhanet")
    throw InputError("method", "expected classical or cmhanet, got '" + options_.method + "'");
  if (options_.estimator == Estimator::Auto)
    options_.estimator = options_.method == "cmhanet" ? Estimator::Lgr : Estimator::Ransac;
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
  if (options_.method == "cmhanet") {
    if (options_.model_path.empty()) throw InputError("model", "method cmhanet needs a model file");
    if (options_.classical_fallback) {
      RegistrationOptions classical = options_;
      classical.method = "classical";
      classical.model_path.clear();
      classical.estimator = Estimator::Ransac;
      fallback_ = std::make_shared<const Registrar>(classical);
    }
    model_ = model::loadModel(model::ModelOptions{options_.model_path, options_.device, options_.threads});
    acceptance_radius_ = model_->config().acceptance_radius;
  }
}

Registrar::~Registrar() = default;

PreparedFrame Registrar::prepare(const PointCloud& cloud) const {
  if (model_) throw InputError("method", "cmhanet registers RGB-D frames (it needs the colour image), not clouds");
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
  // The network replaces FPFH; the geometry (ICP cloud, overlap) stays classical.
  PreparedFrame prepared = prepareGeometry(cloud, !model_);
  prepared.timings.insert(prepared.timings.begin(), {"points", points_seconds});
  if (model_) {
    start = Clock::now();
    // Reuse this frame's points when they were back-projected as the model was trained.
    const DepthOptions trained = model_->depthOptions();
    const bool same = trained.depth_min == options_.depth.depth_min && trained.depth_max == options_.depth.depth_max &&
                      options_.depth.stride == 1;
    prepared.encoding = same ? model_->encode(frame, cloud.points) : model_->encode(frame);
    prepared.timings.push_back({"encode", secondsSince(start)});
  }
  return prepared;
}

double PreparedFrame::prepareSeconds() const { return totalSeconds(timings); }

std::shared_ptr<const PreparedFrame> Registrar::forStorage(const std::shared_ptr<const PreparedFrame>& frame) const {
  if (!model_ || !frame || !frame->encoding) return frame;
  auto encoding = model_->compact(frame->encoding);
  if (encoding == frame->encoding) return frame;
  auto kept = std::make_shared<PreparedFrame>(*frame);  // the fallback cache stays shared
  kept->encoding = std::move(encoding);
  return kept;
}

Correspondences Registrar::matches(const PreparedFrame& source, const PreparedFrame& target) const {
  if (model_) return model_->match(*source.encoding, *target.encoding);
  return matchDescriptors(source.coarse, source.descriptors, target.coarse, target.descriptors, options_.mutual_filter);
}

RansacOptions Registrar::ransacOptions() const {
  RansacOptions ransac_options;
  ransac_options.inlier_threshold = inlierThreshold();
  ransac_options.threads = options_.threads;
  // The network's plane matches count as in LGR; FPFH's count 1 (at plane_vote
  // the classical front end registers fewer training pairs).
  // Why: doc/decisions/model-plane-vote.md
  ransac_options.plane_vote = model_ ? options_.plane_vote : 1.0;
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
  result.front_end = model_ ? FrontEnd::Network : FrontEnd::Classical;
  if (source.coarse.empty() || target.coarse.empty())
    result.message = "empty frame: nothing to register";
  else if (model_ && !(source.encoding && target.encoding))
    result.message = "frames were prepared without the network (prepare them with this registrar)";
  return result;
}

RegistrationResult Registrar::align(const PreparedFrame& source, const PreparedFrame& target,
                                    const Eigen::Matrix4d* initial_guess) const {
  return align(source, target, initial_guess, options_.cross_check);
}

bool UniquenessWaiver::needsCheck(const Eigen::Matrix4d& T) const {
  return posesApart(T, T_target_source, degrees, metres);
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
  if (model_ && fallback_ && (!result.success || cross_check))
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

double Registrar::evidence(const RegistrationResult& result) const {
  const double colour = std::isnan(result.colour_agreement) ? options_.min_colour_agreement : result.colour_agreement;
  return colour - kEvidenceFreeSpaceWeight * result.free_space;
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

void Registrar::judge(const PreparedFrame& source, const PreparedFrame& target, RegistrationResult& result,
                      const std::string& accepted) const {
  if (options_.refine_icp && !source.fine.empty() && !target.fine.empty()) {
    const PointKdTree target_tree(target.fine.points);  // one for every pass
    refineWithIcp(source.fine.points, target, target_tree, result, options_.icp_distances, options_.icp_iterations);
    test(source, target, &target_tree, result, accepted);
  } else {
    test(source, target, nullptr, result, accepted);
  }
}

void Registrar::refineWithIcp(const Points& source, const PreparedFrame& target, const PointKdTree& target_tree,
                              RegistrationResult& result, const std::vector<double>& distances,
                              int max_iterations) const {
  const auto start = Clock::now();
  IcpOptions pass;
  pass.max_iterations = max_iterations;
  pass.threads = options_.threads;
  for (double distance : distances) {
    pass.max_correspondence_distance = distance;
    const IcpResult icp = pointToPlaneIcp(source, target.fine, target_tree, result.T_target_source, pass);
    result.T_target_source = icp.T_target_source;
    result.covariance = icp.covariance;
    result.fitness = icp.fitness;
    result.rmse = icp.rmse;
    result.conditioning = icp.conditioning;
  }
  result.timings.push_back({"icp", secondsSince(start)});
}

void Registrar::test(const PreparedFrame& source, const PreparedFrame& target, const PointKdTree* target_tree,
                     RegistrationResult& result, const std::string& accepted) const {
  if (target_tree) {
    if (!options_.icp_distances.empty()) {  // judged on the pairs of the last pass, at its distance
      const auto colour_start = Clock::now();
      const ColourAgreement colour = colourAgreement(source.fine, target.fine, *target_tree, result.T_target_source,
                                                     options_.icp_distances.back());
      if (colour.judged) result.colour_agreement = colour.correlation;
      result.timings.push_back({"colour", secondsSince(colour_start)});
    }
    result.inlier_indices = inlierIndices(result.correspondences, result.T_target_source, inlierThreshold());
  }
  // Same definition as the benchmark pairs files: 5 cm radius on the feature grid.
  result.overlap = overlapRatio(source.coarse.points, target.coarse.points, result.T_target_source, 0.05);
  result.structure_overlap =
      std::min(overlapRatio(source.structure, target.coarse.points, result.T_target_source, 0.05),
               overlapRatio(target.structure, source.coarse.points, result.T_target_source.inverse(), 0.05));
  if (!source.fine.empty() && !target.fine.empty()) {
    const auto start = Clock::now();
    result.free_space =
        std::max(freeSpaceViolation(source.fine.points, target.fine.points, result.T_target_source),
                 freeSpaceViolation(target.fine.points, source.fine.points, result.T_target_source.inverse()));
    result.timings.push_back({"free space", secondsSince(start)});
  }
  result.inliers = static_cast<int>(result.inlier_indices.size());
  result.inlier_ratio =
      result.correspondences.empty() ? 0.0 : static_cast<double>(result.inliers) / result.correspondences.size();

  const bool tight = !options_.refine_icp;  // without ICP there is no fitness or residual to judge
  const std::pair<SuccessTerm, bool> terms[] = {
      {kInliers, result.inliers >= options_.min_inliers},
      {kInlierRatio, result.inlier_ratio >= options_.min_inlier_ratio},
      {kOverlap, result.overlap >= options_.min_overlap},
      {kFitness, tight || result.fitness >= options_.min_fitness},
      {kResidual, tight || result.rmse <= options_.max_rmse},
      {kFreeSpace, result.free_space <= options_.max_free_space},
      {kStructureOverlap, result.structure_overlap >= options_.min_structure_overlap},
      {kColourAgreement,
       std::isnan(result.colour_agreement) || result.colour_agreement >= options_.min_colour_agreement}};
  result.failed_terms = 0;
  for (const auto& [term, passed] : terms)
    if (!passed) result.failed_terms |= term;
  result.success = result.failed_terms == 0;
  result.rejection = result.success ? Rejection::None : Rejection::FailedTest;
  if (result.success) {
    result.message = accepted;
  } else {
    result.message =
        "rejected: " + std::to_string(result.inliers) + " inliers (need " + std::to_string(options_.min_inliers) +
        "), overlap " + std::to_string(result.overlap) + " (need " + std::to_string(options_.min_overlap) +
        "), inlier ratio " + std::to_string(result.inlier_ratio) + " (need " +
        std::to_string(options_.min_inlier_ratio) + "), ICP fitness " + std::to_string(result.fitness) + " (need " +
        std::to_string(options_.min_fitness) + "), ICP residual " + std::to_string(result.rmse) + " m (at most " +
        std::to_string(options_.max_rmse) + "), free-space violation " + std::to_string(result.free_space) +
        " (at most " + std::to_string(options_.max_free_space) + "), structure overlap " +
        std::to_string(result.structure_overlap) + " (need " + std::to_string(options_.min_structure_overlap) +
        "), colour agreement " +
        (std::isnan(result.colour_agreement) ? std::string("not judged") : std::to_string(result.colour_agreement)) +
        " (need " + std::to_string(options_.min_colour_agreement) + ")";
  }
}

void Registrar::checkUniqueness(const PreparedFrame& source, const PreparedFrame& target, RegistrationResult& result,
                                const UniquenessWaiver* waiver) const {
  const UniquenessOptions& u = options_.uniqueness;
  if (!result.success || !u.enabled || !options_.refine_icp || source.fine.empty() || target.fine.empty()) return;
  if (waiver && !waiver->needsCheck(result.T_target_source)) return;  // the caller's estimate already agrees
  const auto start = Clock::now();
  const PointKdTree target_tree(target.fine.points);
  const Eigen::Matrix4d& T = result.T_target_source;
  const Eigen::Vector3d centre =
      T.topLeftCorner<3, 3>() * source.fine.points.colwise().mean().transpose().cast<double>() +
      T.topRightCorner<3, 1>();
  result.rival_fitness_ratio = 0.0;
  // Each start runs ICP's first pass alone with every kSparseProbeStride-th
  // source point (the fitness of a sample is the fitness, near enough); only a
  // start that settles apart and fits within kSparseProbeGate of the bar, the
  // accepted pose measured alike, is refined with every point and judged whole.
  Points sparse(static_cast<Eigen::Index>((source.fine.points.rows() + kSparseProbeStride - 1) / kSparseProbeStride),
                3);
  for (Eigen::Index k = 0; k < sparse.rows(); ++k) sparse.row(k) = source.fine.points.row(k * kSparseProbeStride);
  const std::vector<double> first_pass(
      options_.icp_distances.begin(),
      options_.icp_distances.begin() + std::min<size_t>(1, options_.icp_distances.size()));
  const auto look = [&](RegistrationResult& pose) {
    refineWithIcp(sparse, target, target_tree, pose, first_pass, kSparseProbeIterations);
  };
  RegistrationResult reference;
  reference.T_target_source = T;
  look(reference);
  Correspondences lent = std::move(result.correspondences);  // to each start in turn, given back below
  for (const Eigen::Matrix4d& from : probeStarts(T, centre, u.probe_deg, u.probe_m)) {
    RegistrationResult rival;
    rival.T_target_source = from;
    look(rival);
    if (!posesApart(rival.T_target_source, T, u.distinct_deg, u.distinct_m) ||
        rival.fitness < kSparseProbeGate * u.fitness_ratio * reference.fitness)
      continue;
    rival.correspondences = std::move(lent);
    const auto give_back = [&] { lent = std::move(rival.correspondences); };
    refineWithIcp(source.fine.points, target, target_tree, rival, options_.icp_distances, options_.icp_iterations);
    // Only a distinct pose that fits about as well needs the whole test.
    if (!posesApart(rival.T_target_source, T, u.distinct_deg, u.distinct_m) ||
        rival.fitness < u.fitness_ratio * result.fitness) {
      give_back();
      continue;
    }
    test(source, target, &target_tree, rival, "ok");
    give_back();
    if (!rival.success) continue;
    result.success = false;
    result.rejection = Rejection::Ambiguous;
    result.rival_fitness_ratio = result.fitness > 0.0 ? rival.fitness / result.fitness : 0.0;
    std::ostringstream why;
    why << std::fixed << std::setprecision(2) << "rejected: ambiguous (ICP started " << u.probe_deg << " deg / "
        << u.probe_m << " m away settled " << rotationErrorDeg(rival.T_target_source, T) << " deg and "
        << translationErrorM(rival.T_target_source, T) << " m from this pose on one that passes as well, at "
        << result.rival_fitness_ratio << " x its ICP fitness: the frames do not pin the pose down)";
    result.message = why.str();
    break;  // one rival is enough to reject: the rest are not worth their ICP
  }
  result.correspondences = std::move(lent);
  result.timings.push_back({"uniqueness", secondsSince(start)});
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
