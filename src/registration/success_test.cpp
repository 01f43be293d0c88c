#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "cmhanet/core/stopwatch.hpp"
#include "cmhanet/features/colour_agreement.hpp"
#include "cmhanet/geometry/visibility.hpp"
#include "cmhanet/refinement/pose_probes.hpp"
#include "cmhanet/registration/confidence.hpp"
#include "cmhanet/registration/front_end.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "cmhanet/registration/registration.hpp"

// The success test: ICP from the estimate, the evidence, the test's terms and
// the uniqueness check; one for every front end.

namespace cmhanet {

namespace {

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

}  // namespace

double Registrar::evidence(const RegistrationResult& result) const {
  const double colour = std::isnan(result.colour_agreement) ? options_.min_colour_agreement : result.colour_agreement;
  return colour - kEvidenceFreeSpaceWeight * result.free_space;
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
  if (confidence_) result.confidence = confidence_->of(result, front_end_->kind());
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

}  // namespace cmhanet
