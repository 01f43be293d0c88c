#pragma once
// A keyframe pose graph: nodes are keyframe poses in the map frame, edges the
// relative poses measured between them (tracked keyframe steps, loop closures),
// each with its covariance. Solved by Ceres (sparse normal Cholesky) with the
// first keyframe held where it is, so that map and odom agree until a loop closes,
// and the keyframes of a loaded map held where that map put them.
// Loop closures are robustified and checked twice: before they enter (against
// what the graph predicts between the two keyframes) and after each solve
// (against what the other constraints settle on). ROS-free; not thread-safe.
#include <Eigen/Core>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "cmhanet/odometry/pose_uncertainty.hpp"

namespace cmhanet::odometry {

struct PoseGraphOptions {
  /// A loop closure whose Mahalanobis distance squared (6 dof) from the graph's
  /// prediction, or from the solved graph, exceeds this is rejected: the chi-square
  /// 99.9 % quantile, so a closure consistent with the covariances passes 999 times in 1000.
  double max_closure_chi2 = 22.46;
  int max_iterations = 50;
};

struct PoseGraphEdge {
  int from = -1, to = -1;
  Eigen::Matrix4d T_from_to = Eigen::Matrix4d::Identity();
  Covariance6 covariance = Covariance6::Identity();  ///< left perturbation in `from`, ROS order
  bool loop = false;                                 ///< a loop closure (robust, may be rejected)
};

struct PoseGraphSolve {
  bool solved = false;
  int iterations = 0;
  double seconds = 0.0;
  double initial_cost = 0.0, final_cost = 0.0;
  int rejected = 0;  ///< closures the solved graph rejected (removed)
};

class PoseGraph {
 public:
  explicit PoseGraph(PoseGraphOptions options = {}) : options_(options) {}

  /// Adds a keyframe at `T_map_keyframe` (its first estimate). A fixed one stays
  /// where it is (a loaded map's); the first one added is fixed when none is, so
  /// that the graph has an anchor.
  void addKeyframe(int id, const Eigen::Matrix4d& T_map_keyframe, bool fixed = false);
  bool hasKeyframe(int id) const { return poses_.count(id) > 0; }
  /// A measured step between two keyframes of the graph (tracked, relocalised).
  void addStep(int from, int to, const Eigen::Matrix4d& T_from_to, const Covariance6& covariance);
  /// A loop closure; added only when it agrees with the graph's prediction of the
  /// step between the two keyframes (Mahalanobis, with the covariance of the steps
  /// along the chain between them, or between each and a fixed keyframe). Returns that distance squared in `chi2` when
  /// given.
  bool addLoopClosure(int from, int to, const Eigen::Matrix4d& T_from_to, const Covariance6& covariance,
                      double* chi2 = nullptr);
  /// Solves the graph; closures it then rejects are removed and it is solved again.
  PoseGraphSolve optimise();

  std::optional<Eigen::Matrix4d> pose(int id) const;
  const std::map<int, Eigen::Matrix4d>& poses() const { return poses_; }
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }
  size_t loopClosures() const;
  /// Whitened residual squared of one edge at the current poses.
  double chi2(const PoseGraphEdge& edge) const;
  void clear();

 private:
  /// The covariance of the step from `from` to `to` composed along the graph's
  /// chain of steps (ids in order); nullopt when the chain is broken.
  std::optional<Covariance6> chainCovariance(int from, int to) const;

  PoseGraphOptions options_;
  std::map<int, Eigen::Matrix4d> poses_;
  std::vector<PoseGraphEdge> edges_;
  std::set<int> fixed_;
};

}  // namespace cmhanet::odometry
