#pragma once
// Loop closing for the odometry: the checked keyframes and their steps form a
// pose graph (PoseGraph); each new keyframe looks for the keyframes it may be
// revisiting (near its pose in the map, the search growing with the path
// travelled since, as drift does), registers itself to them with the global
// front end (only a claimed answer counts) and adds what the graph accepts as a
// loop closure; the solved graph gives map <- odom. ROS-free; thread-safe (the
// check and relocalisation threads feed it, the worker reads map <- odom).
#include <Eigen/Core>
#include <map>
#include <mutex>
#include <vector>

#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/keyframe_store.hpp"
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
  double max_solve_seconds = 0.0;  ///< the longest solve (with its re-solves after a rejection)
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
  bool changed() const { return !matched.empty() || solve.rejected > 0; }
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
  /// Forgets the graph (an odometry reset).
  void clear();

 private:
  void addNode(int id, double stamp, int from, const Eigen::Matrix4d& T_odom, const Eigen::Matrix4d& T_from_id,
               const Covariance6& covariance);
  Covariance6 closureCovariance() const;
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
  int newest_ = -1;
  LoopClosureStats stats_;                  ///< the counters; keyframes and accepted are read off the graph
  mutable std::mutex map_from_odom_mutex_;  // the worker reads it every frame
  Eigen::Matrix4d map_from_odom_ = Eigen::Matrix4d::Identity();
};

}  // namespace cmhanet::odometry
