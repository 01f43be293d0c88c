#pragma once
// Registrar: two frames in, one RegistrationResult out. It runs the chain: its
// front end (FeatureFrontEnd: CMHANet or classical FPFH) prepares and matches,
// the estimator proposes a pose, ICP refines it, the success test judges it, and
// a rejected network answer goes on to the classical fallback.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cmhanet/estimation/estimators.hpp"
#include "cmhanet/features/correspondence.hpp"
#include "cmhanet/features/fpfh.hpp"
#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet/geometry/planes.hpp"
#include "cmhanet/geometry/point_cloud.hpp"
#include "cmhanet/geometry/rgbd_frame.hpp"
#include "cmhanet/refinement/icp.hpp"

namespace cmhanet {

namespace model {
class CmhanetModel;
struct FrameEncoding;
}  // namespace model

class FeatureFrontEnd;
class ConfidenceModel;

/// Auto: the front end's own, LGR for the network's grouped matches, RANSAC for FPFH's.
enum class Estimator { Auto, Ransac, Lgr, WeightedSvd };

/// Which front end gave a result: the classical one alone, the network, or the
/// classical one after the network (its fallback for a rejection, or its cross-check).
enum class FrontEnd { Classical, Network, ClassicalFallback, ClassicalCrossCheck };
/// "classical", "cmhanet", "classical (fallback)", "classical (cross-check)": for display and JSON.
std::string toString(FrontEnd front_end);
/// Whether the classical front end answered after the network.
inline bool classicalAfterNetwork(FrontEnd f) {
  return f == FrontEnd::ClassicalFallback || f == FrontEnd::ClassicalCrossCheck;
}

/// Why a result is not claimed.
enum class Rejection {
  None,               ///< claimed
  NothingToRegister,  ///< an empty frame, or one prepared without the network
  NoConsensus,        ///< the estimator found no pose
  FailedTest,         ///< the pose failed a term of the success test (RegistrationResult::failed_terms)
  Ambiguous,          ///< it passed, but a distinct pose nearby passes as well (UniquenessOptions)
};
/// "none", "nothing to register", "no consensus", "failed the success test", "ambiguous".
std::string toString(Rejection rejection);

/// The success test's terms, as bits of RegistrationResult::failed_terms.
enum SuccessTerm : unsigned {
  kInliers = 1u << 0,
  kInlierRatio = 1u << 1,
  kOverlap = 1u << 2,
  kFitness = 1u << 3,
  kResidual = 1u << 4,
  kFreeSpace = 1u << 5,
  kStructureOverlap = 1u << 6,
  kColourAgreement = 1u << 7,
};
/// The names of the terms set in `terms` ("inliers", "colour agreement", ...).
std::vector<std::string> successTermNames(unsigned terms);

/// Parses "auto", "ransac", "lgr", "svd"; throws InputError("estimator", ...) otherwise.
Estimator estimatorFromString(const std::string& name);
std::string toString(Estimator estimator);

/// Whether an accepted pose is the only one the frames support. ICP is started
/// again from the pose turned by +-probe_deg about each axis (through the
/// source's centre) and moved by +-probe_m along each: when a start settles on a
/// pose more than distinct_deg or distinct_m away that passes the same success
/// test with at least fitness_ratio x the accepted pose's ICP fitness, the frames
/// do not pin the pose down (a plane-dominated, box-like or repeated scene) and
/// the result is rejected as ambiguous. A pose found by the front end is probed;
/// one handed to Registrar::refine is not.
struct UniquenessOptions {
  bool enabled = true;
  double probe_deg = 20.0;
  double probe_m = 0.2;
  double distinct_deg = 5.0;
  double distinct_m = 0.1;
  double fitness_ratio = 0.9;
};

/// An independent estimate of the pose a caller holds (a tracker's step): an
/// answer within `degrees` and `metres` of it is confirmed by it, so the
/// uniqueness check, the dearest part of the success test, is spent only on an
/// answer that would correct it. Whichever front end answers (the network or its
/// classical fallback) applies it to its own answer on its own frames.
struct UniquenessWaiver {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  double degrees = 0.0;
  double metres = 0.0;
  /// Whether a result at `T` still needs the check (it is apart from this estimate).
  bool needsCheck(const Eigen::Matrix4d& T) const;
};

struct RegistrationOptions {
  std::string method = "classical";  ///< "classical" (FPFH) or "cmhanet" (needs model_path)
  std::string model_path;            ///< TorchScript model for "cmhanet"
  std::string device = "cpu";        ///< "cpu" or "cuda" for the model
  DepthOptions depth;
  float voxel = 0.05f;                ///< features on this grid; matches within 1.5 x voxel are inliers
  float normal_radius_factor = 2.0f;  ///< normal radius = factor * voxel
  float fpfh_radius_factor = 5.0f;    ///< FPFH radius = factor * voxel
  bool mutual_filter = true;
  Estimator estimator = Estimator::Auto;
  /// What a match of dominant plane to dominant plane counts for in a pose's
  /// support (LgrOptions::plane_vote; the network's RANSAC too, FPFH's counts 1).
  /// Why: doc/decisions/model-plane-vote.md
  double plane_vote = 0.01;
  /// LGR's candidates from sets of agreeing matches (LgrOptions::consensus).
  /// Why: doc/decisions/model-lgr-consensus.md
  ConsensusOptions consensus;
  bool refine_icp = true;
  float icp_voxel = 0.025f;  ///< ICP runs on this finer grid
  int icp_iterations = 30;   ///< at most, per ICP pass
  /// Coarse-to-fine ICP: one pass per correspondence distance (metres); empty: 2 x
  /// and 0.8 x icp_voxel.
  std::vector<double> icp_distances;
  /// The success test, one for every front end (the network's result and the
  /// classical fallback's are judged alike). Chosen by bench/research/fit_success.py
  /// (bench/research/fit_runs.sh) on pairs of the two training scenes (redkitchen
  /// 0-699, TUM fr1/rpy; near and far pairs) for both front ends, as found and with
  /// the ground truth slid along each target's dominant plane (hard negatives): the
  /// most right claims with no wrong claim of either front end, no term laxer than
  /// the test in use (--tighten-only).
  /// Why: doc/decisions/success-test.md
  /// Success needs at least this many correspondences within the inlier
  /// threshold after refinement ...
  int min_inliers = 5;
  /// ... this fraction of the correspondences as inliers ...
  double min_inlier_ratio = 0.02;
  /// ... this estimated overlap ...
  double min_overlap = 0.2;
  /// ... this ICP fitness (last pass) ...
  double min_fitness = 0.1;
  /// ... at most this point-to-plane residual (RMS, metres) in the last ICP pass ...
  double max_rmse = 0.0085;
  /// ... at most this share of either frame's points in the space the other
  /// camera saw through (freeSpaceViolation, both ways): a wrong alignment of
  /// plane-rich scenes can fit its ICP residual and still put a wall in front of
  /// what the other camera saw. Physics, not appearance: the same for every sensor ...
  double max_free_space = 0.02;
  /// ... at least this structure overlap (RegistrationResult::structure_overlap) ...
  double min_structure_overlap = 0.05;
  /// ... and at least this grey-level correlation of the points ICP paired
  /// (RegistrationResult::colour_agreement; a pair that cannot be judged, e.g. a
  /// depth-only camera or a uniform wall, passes; -1 turns the term off). The
  /// training scenes have no wrong claim it must remove, so fit_success.py raises
  /// it as far as 0.5 % of the right claims there allows (--colour-budget); wrong
  /// answers mostly fall below it, right ones rarely.
  /// Why: doc/decisions/success-test.md
  double min_colour_agreement = 0.45;
  /// Network path: when its own result is rejected, register the frames again
  /// with the classical front end (FPFH + RANSAC) and keep that if it succeeds.
  bool classical_fallback = true;
  /// Network path with the fallback: run the classical front end on every pair,
  /// not only on rejections, and when both pass keep the one with the better
  /// evidence (Registrar::evidence). Twice the work per pair; off by default.
  bool cross_check = false;
  /// The last term of the success test: the accepted pose must be the only one
  /// nearby that passes (UniquenessOptions).
  UniquenessOptions uniqueness;
  /// Threads of every stage (OpenMP, libtorch). One: a node shares its computer
  /// with the tracker and the driver; the tools take --threads N.
  int threads = 1;
};

/// What a frame costs to prepare once: reusable for any number of pairs (a
/// keyframe is prepared once, then matched against every new frame).
struct StageTiming {
  std::string stage;
  double seconds = 0.0;
};

/// Adds each stage of `from` to the same-named stage of `into` (appends new ones).
void accumulateTimings(std::vector<StageTiming>& into, const std::vector<StageTiming>& from);

/// The stages' seconds, summed.
double totalSeconds(const std::vector<StageTiming>& timings);

struct PreparedFrame {
  PointCloud coarse;           ///< features live here (points + normals)
  PointCloud fine;             ///< ICP cloud (points + normals)
  Points structure;            ///< the feature-grid points off the frame's dominant plane (the success test reads them)
  std::optional<Plane> plane;  ///< that plane (feature grid), when there is one
  Descriptors descriptors;     ///< classical front end
  std::shared_ptr<const model::FrameEncoding> encoding;  ///< CMHANet front end
  std::vector<StageTiming> timings;                      ///< points, voxel, normals, fpfh | encode
  /// The classical fallback's own preparation of `fine` (its grid, normals, FPFH),
  /// made the first time a fallback needs it and then kept, shared by copies: a
  /// keyframe, or a frame being relocalised, meets the fallback again and again.
  struct FallbackCache {
    std::mutex mutex;
    std::shared_ptr<const PreparedFrame> frame;
  };
  std::shared_ptr<FallbackCache> fallback_cache = std::make_shared<FallbackCache>();

  double prepareSeconds() const;
};

struct RegistrationResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  bool success = false;
  std::string message;  ///< why it failed, or what was used
  FrontEnd front_end = FrontEnd::Classical;
  Rejection rejection = Rejection::NothingToRegister;  ///< None exactly when `success`
  unsigned failed_terms = 0;                           ///< SuccessTerm bits the pose failed
  bool failed(SuccessTerm term) const { return (failed_terms & term) != 0; }
  int inliers = 0;
  double inlier_ratio = 0.0;
  double overlap = 0.0;       ///< fraction of source points (feature grid) with a target within 5 cm
  double fitness = 0.0;       ///< last ICP pass: fraction of ICP-grid source points with a target within its distance
  double rmse = 0.0;          ///< last ICP pass: point-to-plane residual RMS over those points (metres)
  double conditioning = 0.0;  ///< last ICP pass: IcpResult::conditioning (near 0: the pose can slide)
  double free_space = 0.0;    ///< the larger freeSpaceViolation of the two directions (ICP clouds)
  /// The overlap of what lies off each frame's dominant plane (5 cm, feature grid),
  /// the smaller of the two directions: low when only a shared floor or wall fits.
  double structure_overlap = 0.0;
  /// Grey-level correlation of the ICP clouds' points paired within the last ICP
  /// distance (colourAgreement); NaN when it cannot be judged (no colours, no
  /// contrast, too few pairs, or no ICP).
  double colour_agreement = std::numeric_limits<double>::quiet_NaN();
  /// The uniqueness check (UniquenessOptions): a distinct pose that passed as
  /// well, when one was found (`success` is then false); its ICP fitness over this
  /// pose's. NaN when the check did not run (a rejected pose, or the check off),
  /// 0 when it ran and found none.
  double rival_fitness_ratio = std::numeric_limits<double>::quiet_NaN();
  /// p(right | evidence) of this answer (ConfidenceModel, fitted on training pairs;
  /// right: within 15 deg and 0.3 m); 0 when nothing was estimated; NaN when the
  /// model file has no confidence beside it.
  double confidence = std::numeric_limits<double>::quiet_NaN();
  Correspondences correspondences;
  std::vector<int> inlier_indices;  ///< into correspondences
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  std::vector<StageTiming> timings;

  double totalSeconds() const;
};

class Registrar {
 public:
  /// Loads the model for method "cmhanet": throws model::ModelError when it cannot.
  explicit Registrar(RegistrationOptions options = {});
  ~Registrar();

  const RegistrationOptions& options() const { return options_; }
  /// The loaded network, or null for the classical front end.
  const model::CmhanetModel* network() const;
  /// The confidence beside the model file, or null (results' confidence then NaN).
  const ConfidenceModel* confidence() const { return confidence_.get(); }

  /// Back-projects, subsamples and describes a frame. Throws InputError.
  PreparedFrame prepare(const RgbdFrame& frame) const;
  /// Same for a point cloud already in metres (3DMatch fragments).
  PreparedFrame prepare(const PointCloud& cloud) const;
  /// The frame as a store keeps it for later: without the network's frame memory
  /// (model::CmhanetModel::compact, ~10 MB a frame), which a match against it builds
  /// again. The same pointer when there is nothing to drop.
  std::shared_ptr<const PreparedFrame> forStorage(const std::shared_ptr<const PreparedFrame>& frame) const;

  /// Estimates T_target_source. `initial_guess`, when given, is used by ICP
  /// when the front end fails (and reported as such). Never throws on a
  /// registration failure: success = false with a message instead.
  RegistrationResult align(const PreparedFrame& source, const PreparedFrame& target,
                           const Eigen::Matrix4d* initial_guess = nullptr) const;
  /// Same, with RegistrationOptions::cross_check given for this call, and, when
  /// `waiver` is given, the uniqueness check (when enabled) skipped for an answer
  /// that agrees with the caller's own estimate (UniquenessWaiver). An answer
  /// rejected as ambiguous goes to the classical fallback like any rejection.
  RegistrationResult align(const PreparedFrame& source, const PreparedFrame& target,
                           const Eigen::Matrix4d* initial_guess, bool cross_check,
                           const UniquenessWaiver* waiver = nullptr) const;
  RegistrationResult align(const RgbdFrame& source, const RgbdFrame& target) const;

  /// Refines a transform found elsewhere (ICP from it) and judges it with the
  /// same success test, against this front end's own matches: no estimator and
  /// no fallback. How a caller checks a pose from another source, and what the
  /// benchmark's hard negatives (perturbed ground truth) are made of.
  RegistrationResult refine(const PreparedFrame& source, const PreparedFrame& target,
                            const Eigen::Matrix4d& T_target_source) const;

 private:
  /// A result that says why the frames cannot be registered (message empty when they can).
  RegistrationResult unregistered(const PreparedFrame& source, const PreparedFrame& target) const;
  Correspondences matches(const PreparedFrame& source, const PreparedFrame& target) const;
  EstimateResult estimate(const PreparedFrame& source, const PreparedFrame& target,
                          const Correspondences& correspondences) const;
  /// The estimators' options: the registrar's thread count, inlier threshold and plane vote.
  RansacOptions ransacOptions() const;
  LgrOptions lgrOptions() const;
  /// Matches within this distance of their target agree with a pose: 1.5 x voxel.
  double inlierThreshold() const;
  /// ICP from result.T_target_source, then the success test: fills the evidence,
  /// `success` and the message (`accepted` when it passes).
  void judge(const PreparedFrame& source, const PreparedFrame& target, RegistrationResult& result,
             const std::string& accepted) const;
  /// ICP of `source` (the ICP cloud, or a sample of it) from result.T_target_source, one
  /// pass per correspondence distance (judge: RegistrationOptions::icp_distances), each
  /// of at most `max_iterations`.
  void refineWithIcp(const Points& source, const PreparedFrame& target, const PointKdTree& target_tree,
                     RegistrationResult& result, const std::vector<double>& distances, int max_iterations) const;
  /// The success test of a pose already refined (`target_tree`: over target.fine, or null without ICP).
  void test(const PreparedFrame& source, const PreparedFrame& target, const PointKdTree* target_tree,
            RegistrationResult& result, const std::string& accepted) const;
  PreparedFrame prepareGeometry(const PointCloud& cloud, bool describe) const;
  /// The classical preparation of a frame from its ICP cloud (`fine`, with normals)
  /// as it is: the same grids the classical front end makes from the frame itself.
  PreparedFrame prepareFromIcpCloud(const PointCloud& fine) const;

  /// What ranks answers that passed the success test: the colour agreement (the
  /// least that passes when unjudged) less 10 x the free-space violation.
  double evidence(const RegistrationResult& result) const;
  /// The uniqueness check (UniquenessOptions) of a passing result of align on these
  /// frames: rejects it as ambiguous when a distinct pose passes as well. Nothing
  /// when the result did not pass, the check is off, or `waiver` (may be null)
  /// says the pose agrees with the caller's own estimate.
  void checkUniqueness(const PreparedFrame& source, const PreparedFrame& target, RegistrationResult& result,
                       const UniquenessWaiver* waiver) const;
  /// An estimator's pose judged into `result`, then probed by the uniqueness check.
  void judgeEstimate(const PreparedFrame& source, const PreparedFrame& target, const EstimateResult& estimate,
                     RegistrationResult& result, const std::string& accepted, const UniquenessWaiver* waiver) const;
  /// Marks the correspondences whose two ends lie on their frames' dominant planes.
  static void markPlaneMatches(const PreparedFrame& source, const PreparedFrame& target,
                               Correspondences& correspondences);
  RegistrationResult alignWithFallback(const PreparedFrame& source, const PreparedFrame& target,
                                       const Eigen::Matrix4d* initial_guess, RegistrationResult network,
                                       const UniquenessWaiver* waiver) const;

  RegistrationOptions options_;
  double acceptance_radius_ = LgrOptions{}.acceptance_radius;  ///< LGR's: the model file's, when there is one
  std::shared_ptr<const FeatureFrontEnd> front_end_;           ///< prepares and matches (method)
  std::shared_ptr<const Registrar> fallback_;                  ///< classical, for classical_fallback
  std::shared_ptr<const ConfidenceModel> confidence_;          ///< beside the model file, when there is one
};

}  // namespace cmhanet
