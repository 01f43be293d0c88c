#pragma once
// Loop closing for the odometry: the checked keyframes and their steps form a
// pose graph (PoseGraph); each new keyframe looks for the keyframes it may be
// revisiting (near its pose in the map, the search growing with the path
// travelled since, as drift does), registers itself to them with the global
// front end (only a claimed answer counts) and adds what the graph accepts as a
// loop closure; the solved graph gives map <- odom. A saved map can be loaded
// (loadMap): its keyframes hold still in the graph, and the session's first
// keyframes are registered to the map's most like them in appearance until one
// is claimed (localised); then map <- odom places the session in that map, and
// the map's keyframes are loop candidates like the session's own. ROS-free;
// thread-safe (the check and relocalisation threads feed it, the worker reads
// map <- odom, a service saves or loads).
#include <Eigen/Core>
#include <deque>
#include <map>
#include <mutex>
#include <vector>

#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/keyframe_store.hpp"
#include "cmhanet/odometry/map_archive.hpp"
#include "cmhanet/odometry/pose_graph.hpp"
#include "cmhanet/odometry/pose_uncertainty.hpp"
#include "cmhanet/registration/registration.hpp"

namespace cmhanet::odometry {

struct LoopClosureOptions {
  bool enabled = true;
  /// A keyframe is a loop candidate within this distance (m) of the new one's map
  /// pose, plus search_per_m times the path travelled between the two (drift).
  double search_radius_m = 0.5;
  double search_per_m = 0.1;
  /// ... and within this angle of its view direction (views further apart rarely overlap).
  double search_angle_deg = 45.0;
  /// A keyframe counts as revisited only after this much path (m) along the chain:
  /// nearer ones are neighbours the chain already links.
  double min_travel_m = 0.5;
  /// Candidates registered per new keyframe, nearest first.
  int candidates_per_keyframe = 1;
  /// Before the session is localised in a loaded map: the map's keyframes
  /// registered per new keyframe, the most alike in appearance first.
  int localise_candidates = 3;
  /// A keyframe nearer than both of these to one the map already keeps (its frame)
  /// is in the graph but not kept in the map: half the tracker's keyframe spacing.
  double map_keyframe_spacing_m = 0.05;
  double map_keyframe_spacing_deg = 5.0;
  /// Per-axis error of a claimed, right global registration (1 sigma; translation
  /// m, rotation rad), what a closure's covariance is: the RMS error of the claimed
  /// right answers of both front ends on the training pairs (doc/decisions/pose-graph.md).
  double closure_sigma_m = 0.024;
  double closure_sigma_rad = 0.0315;
  StepNoiseModel step_noise;  ///< a tracked keyframe step's covariance
  PoseGraphOptions graph;
};

/// What a map client reads; counters since the last clear().
struct LoopClosureStats {
  int keyframes = 0;   ///< in the graph now
  int candidates = 0;  ///< registered to find a closure
  int verified = 0;    ///< of those, claimed by the global front end
  int accepted = 0;    ///< of those, in the graph now
  int rejected = 0;    ///< verified, but refused or later dropped by the graph
  double last_solve_seconds = 0.0;
  double max_solve_seconds = 0.0;                  ///< the longest solve (with its re-solves after a rejection)
  int map_keyframes = 0;                           ///< of a loaded map (0: none loaded)
  bool localised = true;                           ///< no map loaded, or the session is placed in it
  int localisation_attempts = 0;                   ///< registrations to the loaded map before it was
  int localised_keyframe = -1, localised_in = -1;  ///< the session's keyframe, the map's (saved id)
};

struct LoopClosureEdge {
  int from = -1, to = -1;
  Eigen::Matrix4d T_from_to = Eigen::Matrix4d::Identity();  ///< as the global front end measured it
  Eigen::Matrix4d T_map_from = Eigen::Matrix4d::Identity(), T_map_to = Eigen::Matrix4d::Identity();
};

struct LoopSearch {
  int tried = 0;
  std::vector<int> matched;  ///< candidates claimed and accepted by the graph
  PoseGraphSolve solve;      ///< when a closure entered
  bool localised = false;    ///< this keyframe placed the session in the loaded map
  bool changed() const { return localised || !matched.empty() || solve.rejected > 0; }
};

class LoopClosure {
 public:
  LoopClosure(const cmhanet::Registrar& registrar, const KeyframeStore& store, LoopClosureOptions options = {});

  /// A checked keyframe (stored) and its step from the one before; `stamp`: its frame's.
  void addKeyframe(const KeyframeCheck& check, double stamp);
  /// A relocalised frame: a keyframe with its step from the one it matched.
  void addRelocalisation(const RelocalisationAttempt& attempt, double stamp);
  /// Looks for and verifies loop closures of keyframe `id`, then solves the graph.
  LoopSearch search(int id);

  /// map <- odom: the newest keyframe's map pose over its odometry pose (identity before a loop closes).
  Eigen::Matrix4d mapFromOdom() const;
  struct MapKeyframe {
    double stamp = 0.0;
    Eigen::Matrix4d T_map_keyframe = Eigen::Matrix4d::Identity();
  };
  /// Keyframe poses in the map, by id.
  std::map<int, MapKeyframe> mapPoses() const;
  std::vector<LoopClosureEdge> closures() const;
  LoopClosureStats stats() const;
  /// Forgets the session's graph (an odometry reset); a loaded map stays, and the
  /// session localises in it again.
  void clear();

  /// Replaces the loaded map (if any) and starts the session's graph again.
  void loadMap(const SavedMap& map);
  /// The map so far becomes the loaded map and the session starts again, to be
  /// localised in it: the odometry restarted where its poses do not follow on
  /// (a clock that jumped back, a looped bag).
  void keepMapAndRestart();
  /// False while a loaded map waits for the session to be localised in it: map <- odom
  /// is not known. Never waits for a solve (the worker asks every frame).
  bool localised() const;
  /// The map as it stands, for saveMap: the loaded keyframes, then the session's
  /// in the graph that came with their frames (Keyframe::source), numbered from 0.
  SavedMap exportMap(const std::string& model_hash) const;
  /// A loaded keyframe's id in the graph (mapPoses(), closures()): -2 - its saved id.
  static int loadedId(int saved_id) { return -2 - saved_id; }

 private:
  void addNode(int id, double stamp, int from, const Eigen::Matrix4d& T_odom, const Eigen::Matrix4d& T_from_id,
               const Covariance6& covariance);
  Covariance6 closureCovariance() const;
  /// Registers session keyframe `id` to the loaded keyframes most like it; the first claimed places the session.
  LoopSearch localise(int id);
  /// A keyframe's prepared frame: the store's, or prepared from its source (a
  /// loaded keyframe, or one the store has let go of). Null when there is neither, or
  /// when that frame cannot be prepared.
  std::shared_ptr<const cmhanet::PreparedFrame> frameOf(int id);
  /// Under mutex_: the graph with only the loaded keyframes.
  void restartGraph();
  void loadLocked(const SavedMap& map);
  SavedMap exportLocked(const std::string& model_hash) const;
  /// Under mutex_: keeps keyframe `id`'s frame for the map unless the map has one near it.
  void keepSource(int id, const Keyframe& keyframe);
  /// Under mutex_: recomputes map <- odom for readers that must not wait for a solve.
  void updateMapFromOdom();

  const cmhanet::Registrar& registrar_;
  const KeyframeStore& store_;
  LoopClosureOptions options_;
  mutable std::mutex mutex_;
  PoseGraph graph_;
  std::map<int, Eigen::Matrix4d> odom_poses_;  ///< keyframe id -> its pose in odom
  std::map<int, double> travelled_;            ///< keyframe id -> path length from the first (m)
  std::map<int, double> stamps_;               ///< keyframe id -> its frame's stamp
  int newest_ = -1;                            ///< the session's newest keyframe in the graph
  /// Counts restartGraph(): a registration made before a reset or a load is dropped.
  uint64_t generation_ = 0;
  std::map<int, SavedKeyframe> loaded_;      ///< by graph id (loadedId)
  std::vector<PoseGraphEdge> loaded_edges_;  ///< the loaded map's (graph ids), kept for saving
  struct Source {
    std::shared_ptr<const cmhanet::CompressedFrame> frame;
    cmhanet::AppearanceDescriptor appearance;
  };
  /// The session's keyframes in the graph, by id, as Keyframe::source kept them:
  /// what a saved map holds, and what a keyframe the store has let go of is
  /// prepared from again when it is a candidate.
  std::map<int, Source> sources_;
  /// Frames prepared from a source (loaded keyframes, and the session's the store
  /// let go of), the most recent few: candidates come again and again while the
  /// camera stays in one place.
  std::map<int, std::shared_ptr<const cmhanet::PreparedFrame>> prepared_;
  std::deque<int> prepared_order_;
  LoopClosureStats stats_;                  ///< the counters; keyframes and accepted are read off the graph
  mutable std::mutex map_from_odom_mutex_;  // the worker reads it every frame
  Eigen::Matrix4d map_from_odom_ = Eigen::Matrix4d::Identity();
  bool map_known_ = true;  ///< stats_.localised, for readers that must not wait for a solve
};

}  // namespace cmhanet::odometry
