#pragma once
// Registrar: two frames in, one RegistrationResult out. It owns the choice of
// front end (CMHANet when a model is loaded, else classical FPFH), estimator
// and refinement, and reports honestly whether it succeeded.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cmhanet/correspondence.hpp"
#include "cmhanet/depth_projection.hpp"
#include "cmhanet/estimators.hpp"
#include "cmhanet/fpfh.hpp"
#include "cmhanet/icp.hpp"
#include "cmhanet/planes.hpp"
#include "cmhanet/point_cloud.hpp"
#include "cmhanet/rgbd_frame.hpp"

namespace cmhanet {

namespace model {
class CmhanetModel;
struct FrameEncoding;
}  // namespace model

enum class Estimator { Ransac, Lgr, WeightedSvd };

/// Parses "ransac", "lgr", "svd"; throws InputError("estimator", ...) otherwise.
Estimator estimatorFromString(const std::string& name);
std::string toString(Estimator estimator);

/// Parses RANSAC's score, "matches" or "geometry" (RansacOptions::geometric_score);
/// throws InputError("ransac_score", ...) otherwise.
bool geometricScoreFromString(const std::string& name);
/// The name geometricScoreFromString reads back.
std::string ransacScoreName(bool geometric_score);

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
  float voxel = 0.05f;                ///< classical front end: features on this grid
  float normal_radius_factor = 2.0f;  ///< normal radius = factor * voxel
  float fpfh_radius_factor = 5.0f;    ///< FPFH radius = factor * voxel
  bool mutual_filter = true;
  Estimator estimator = Estimator::Ransac;
  RansacOptions ransac;
  LgrOptions lgr;
  bool refine_icp = true;
  float icp_voxel = 0.025f;  ///< ICP runs on this finer grid
  IcpOptions icp;            ///< per pass; max_correspondence_distance comes from the schedule
  /// Coarse-to-fine ICP: one pass per correspondence distance (metres).
  std::vector<double> icp_distances{0.05, 0.02};
  /// The network's matches pull ICP too, at this share (IcpOptions::anchor_weight;
  /// 0: point-to-plane alone), within 1.5 x voxel (the inlier threshold). Off by
  /// default: the matches within reach of a wrong pose are the ones that agree
  /// with it, so the anchors lock in LGR's wrong poses on unseen scenes. The
  /// network's front end only: FPFH's matches, with far more outliers, pull the
  /// classical one off. Why: doc/decisions/model-icp-anchors.md
  double icp_anchor_weight = 0.0;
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
  /// LGR's runners-up (LgrOptions::hypotheses > 1) are judged only when they lay
  /// at least this share of the source's feature grid onto the target before ICP
  /// (the success test asks min_overlap after it): 0.05 spares the ICP of
  /// runners-up that cannot pass and keeps every right training-scene claim.
  /// Why: doc/decisions/model-lgr-runners-up.md
  double hypothesis_min_overlap = 0.05;
  /// Network path with LGR: when LGR's pose is rejected (by the success test or
  /// as ambiguous), RANSAC over the same matches, plane matches counting
  /// lgr.plane_vote, gives a second pose, judged and probed alike; it stands when
  /// it passes, else LGR's rejected result does. Before any classical fallback.
  /// Off: its few extra training-scene pairs do not outweigh the wrong claims it
  /// makes on unseen scenes with other weights, and with the fallback it changes
  /// no validation answer of the shipped model.
  /// Why: doc/decisions/model-second-opinions.md
  bool ransac_second_opinion = false;
  /// Network path with LGR: when LGR's pose is rejected or missing (and the RANSAC
  /// second opinion, when on, did not pass), LGR again over the same matches with
  /// every candidate refined before ranking (LgrOptions::refine_candidates), judged
  /// and probed alike; it stands when it passes. Off.
  /// Why: doc/decisions/model-second-opinions.md
  bool refined_second_opinion = false;
  /// Network path: when its answer is still rejected, the source is encoded again
  /// with its points turned about its camera by +-this many degrees about the
  /// camera's x axis and about its y axis (four looks; the image sampled where the
  /// points really lie), each look matched, estimated, judged and probed alike; of
  /// the looks that pass, the best evidence that confirms itself (both frames
  /// encoded once more, turned half its rotation each way, the network finds the
  /// same pose) becomes the estimate, still rejected: a look's answer is never
  /// claimed, and the fallback runs after it as after any rejection. The
  /// network was trained with the source turned up to 60 deg and misses pairs
  /// turned further (the synthetic views). 0 turns it off. Before any fallback.
  /// On by default here; the node turns it off (node_options.cpp: it uses claimed
  /// results only). Why: doc/decisions/model-rotated-looks.md
  /// The looks encode the ICP cloud, so they need refine_icp.
  double rotated_looks_deg = 45.0;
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
  int threads = 2;
};

/// Sets both grids and the thresholds that scale with them: RANSAC inliers at
/// 1.5 x voxel, ICP passes at 2 x and 0.8 x icp_voxel.
void setVoxelSizes(RegistrationOptions& options, float voxel, float icp_voxel);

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
  /// The frame without its depth (colour, camera models): what a rotated look
  /// (RegistrationOptions::rotated_looks_deg) encodes again. Kept only when they are on.
  std::optional<RgbdFrame> colour_view;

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
  std::string message;    ///< why it failed, or what was used
  std::string front_end;  ///< "classical", "cmhanet", "classical (fallback)" or "classical (cross-check)"
  /// Which of the estimator's poses this is: 1 its best supported, k its k-th
  /// distinct one (LgrOptions::hypotheses).
  int hypothesis = 1;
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
  const model::CmhanetModel* network() const { return model_.get(); }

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
  /// Refines and judges each candidate so, and keeps the one the estimator's
  /// runners-up are chosen by: of those that pass, the best colour agreement
  /// less free-space violation; the first when none passes (a candidate that lays
  /// under hypothesis_min_overlap of the frames on each other is not judged).
  /// RegistrationResult::hypothesis says which (1-based). Throws InputError when
  /// there is none.
  RegistrationResult refine(const PreparedFrame& source, const PreparedFrame& target,
                            const std::vector<Eigen::Matrix4d>& candidates) const;
  /// The rotated looks' guard (network front end; the source prepared with the
  /// looks on, so that both frames keep their colour views): whether the source
  /// encoded again turned by half this pose's rotation, and the target by the
  /// inverse half, lead the network, LGR and ICP back to this pose, within
  /// UniquenessOptions' distinct_deg/_m.
  bool confirmsItself(const PreparedFrame& source, const PreparedFrame& target,
                      const Eigen::Matrix4d& T_target_source) const;

 private:
  /// A result that says why the frames cannot be registered (message empty when they can).
  RegistrationResult unregistered(const PreparedFrame& source, const PreparedFrame& target) const;
  Correspondences matches(const PreparedFrame& source, const PreparedFrame& target) const;
  EstimateResult estimate(const PreparedFrame& source, const PreparedFrame& target,
                          const Correspondences& correspondences) const;
  RansacOptions ransacOptions() const;
  /// options.lgr with the registrar's thread count (LgrOptions::threads).
  LgrOptions lgrOptions() const;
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
  /// Judges `alternatives` (numbered 2, 3, ...) beside `best`, already judged,
  /// and returns the one kept.
  RegistrationResult chooseHypothesis(const PreparedFrame& source, const PreparedFrame& target,
                                      const std::vector<PoseHypothesis>& alternatives, RegistrationResult best) const;
  /// The uniqueness check (UniquenessOptions) of a passing result of align on these
  /// frames: rejects it as ambiguous when a distinct pose passes as well. Nothing
  /// when the result did not pass, the check is off, or `waiver` (may be null)
  /// says the pose agrees with the caller's own estimate.
  void checkUniqueness(const PreparedFrame& source, const PreparedFrame& target, RegistrationResult& result,
                       const UniquenessWaiver* waiver) const;
  /// A second estimator's pose over `rejected`'s matches (RANSAC for
  /// ransac_second_opinion, LGR with refined candidates for refined_second_opinion),
  /// judged and probed; returned when it passes, else `rejected` as it was.
  RegistrationResult secondOpinion(const PreparedFrame& source, const PreparedFrame& target,
                                   RegistrationResult rejected, const UniquenessWaiver* waiver, bool refined_lgr) const;
  /// An estimator's pose (and its runners-up when the pose fails) judged into
  /// `result`, then probed by the uniqueness check: align's first look and each
  /// rotated look alike.
  void judgeEstimate(const PreparedFrame& source, const PreparedFrame& target, const EstimateResult& estimate,
                     RegistrationResult& result, const std::string& accepted, const UniquenessWaiver* waiver) const;
  /// The rotated looks (RegistrationOptions::rotated_looks_deg) at a rejected
  /// network answer: the best look that passes and confirms itself, as a rejected
  /// result with the look's pose, else `rejected` as it was.
  RegistrationResult rotatedLooks(const PreparedFrame& source, const PreparedFrame& target, RegistrationResult rejected,
                                  const UniquenessWaiver* waiver) const;
  /// The frame's encoding with its points turned by `turn` about its camera (needs
  /// colour_view), or the encoding it has when the turn is none.
  std::shared_ptr<const model::FrameEncoding> encodeTurned(const PreparedFrame& frame,
                                                           const Eigen::Matrix3d& turn) const;
  /// The network's matches of the two frames, each encoded turned by its own turn,
  /// the matches' ends turned back.
  Correspondences matchTurned(const PreparedFrame& source, const PreparedFrame& target,
                              const Eigen::Matrix3d& source_turn, const Eigen::Matrix3d& target_turn) const;
  /// Marks the correspondences whose two ends lie on their frames' dominant planes.
  static void markPlaneMatches(const PreparedFrame& source, const PreparedFrame& target,
                               Correspondences& correspondences);
  RegistrationResult alignWithFallback(const PreparedFrame& source, const PreparedFrame& target,
                                       const Eigen::Matrix4d* initial_guess, RegistrationResult network,
                                       const UniquenessWaiver* waiver) const;

  RegistrationOptions options_;
  std::shared_ptr<const model::CmhanetModel> model_;
  std::shared_ptr<const Registrar> fallback_;  ///< classical, for classical_fallback
};

}  // namespace cmhanet
