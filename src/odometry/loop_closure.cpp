#include "cmhanet/odometry/loop_closure.hpp"

#include <algorithm>

#include "cmhanet/registration/metrics.hpp"

namespace cmhanet::odometry {

LoopClosure::LoopClosure(const cmhanet::Registrar& registrar, const KeyframeStore& store, LoopClosureOptions options)
    : registrar_(registrar), store_(store), options_(options), graph_(options.graph) {}

Covariance6 LoopClosure::closureCovariance() const {
  Covariance6 cov = Covariance6::Zero();
  const double t = options_.closure_sigma_m * options_.closure_sigma_m,
               r = options_.closure_sigma_rad * options_.closure_sigma_rad;
  cov.diagonal() << t, t, t, r, r, r;
  return cov;
}

void LoopClosure::addNode(int id, double stamp, int from, const Eigen::Matrix4d& T_odom,
                          const Eigen::Matrix4d& T_from_id, const Covariance6& covariance) {
  // Under mutex_.
  if (graph_.hasKeyframe(id)) return;
  if (graph_.poses().empty()) {
    graph_.addKeyframe(id, T_odom);  // the anchor: map = odom until a loop closes
    travelled_[id] = 0.0;
  } else if (graph_.hasKeyframe(from)) {
    graph_.addKeyframe(id, *graph_.pose(from) * T_from_id);
    graph_.addStep(from, id, T_from_id, covariance);
    travelled_[id] = travelled_[from] + T_from_id.topRightCorner<3, 1>().norm();
  } else {
    // Its keyframe before never reached the graph (its check was skipped or it
    // could not be prepared): linked to the newest by the odometry between them,
    // the noise of one step for each tracked keyframe step it spans.
    const Eigen::Matrix4d T_newest_id = odom_poses_.at(newest_).inverse() * T_odom;
    graph_.addKeyframe(id, *graph_.pose(newest_) * T_newest_id);
    graph_.addStep(newest_, id, T_newest_id, std::max(1, id - newest_) * stepNoise(T_newest_id, options_.step_noise));
    travelled_[id] = travelled_[newest_] + T_newest_id.topRightCorner<3, 1>().norm();
  }
  odom_poses_[id] = T_odom;
  stamps_[id] = stamp;
  newest_ = std::max(newest_, id);
  updateMapFromOdom();
}

void LoopClosure::addKeyframe(const KeyframeCheck& check, double stamp) {
  if (!options_.enabled || !check.stored) return;
  std::lock_guard<std::mutex> lock(mutex_);
  addNode(check.keyframe_id, stamp, check.previous_id, check.T_odom_keyframe, check.T_previous_keyframe,
          stepNoise(check.T_previous_keyframe, options_.step_noise));
}

void LoopClosure::addRelocalisation(const RelocalisationAttempt& attempt, double stamp) {
  if (!options_.enabled || !attempt.success) return;
  std::lock_guard<std::mutex> lock(mutex_);
  addNode(attempt.keyframe_id, stamp, attempt.matched_id, attempt.T_odom_frame, attempt.result.T_target_source,
          closureCovariance());
}

LoopSearch LoopClosure::search(int id) {
  LoopSearch search;
  if (!options_.enabled) return search;
  std::vector<int> candidates;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto pose = graph_.pose(id);
    if (!pose) return search;
    std::vector<std::pair<double, int>> ranked;
    for (const auto& [other, T_map_other] : graph_.poses()) {
      const double path = std::abs(travelled_[id] - travelled_[other]);
      if (other == id || path < options_.min_travel_m) continue;
      const double distance = cmhanet::translationErrorM(*pose, T_map_other);
      if (distance <= options_.search_radius_m + options_.search_per_m * path &&
          cmhanet::rotationErrorDeg(*pose, T_map_other) <= options_.search_angle_deg)
        ranked.emplace_back(distance, other);
    }
    std::sort(ranked.begin(), ranked.end());
    for (const auto& [distance, other] : ranked)
      if (static_cast<int>(candidates.size()) < options_.candidates_per_keyframe) candidates.push_back(other);
  }
  const auto current = store_.get(id);
  if (!current) return search;
  // Registered without the graph's lock: the relocalisation thread may add to it meanwhile.
  std::vector<std::pair<int, cmhanet::RegistrationResult>> verified;
  for (int other : candidates) {
    const auto candidate = store_.get(other);
    if (!candidate) continue;
    ++search.tried;
    cmhanet::RegistrationResult result = registrar_.align(*current->frame, *candidate->frame);
    if (result.success) verified.emplace_back(other, std::move(result));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.candidates += search.tried;
  stats_.verified += static_cast<int>(verified.size());
  for (const auto& [other, result] : verified)
    if (graph_.addLoopClosure(other, id, result.T_target_source, closureCovariance()))
      search.matched.push_back(other);
    else
      ++stats_.rejected;
  if (!search.matched.empty()) {
    search.solve = graph_.optimise();
    stats_.last_solve_seconds = search.solve.seconds;
    stats_.max_solve_seconds = std::max(stats_.max_solve_seconds, search.solve.seconds);
    stats_.rejected += search.solve.rejected;
  }
  updateMapFromOdom();
  return search;
}

void LoopClosure::updateMapFromOdom() {
  const Eigen::Matrix4d T = newest_ < 0 ? Eigen::Matrix4d::Identity()
                                        : Eigen::Matrix4d(*graph_.pose(newest_) * odom_poses_.at(newest_).inverse());
  std::lock_guard<std::mutex> lock(map_from_odom_mutex_);
  map_from_odom_ = T;
}

Eigen::Matrix4d LoopClosure::mapFromOdom() const {
  std::lock_guard<std::mutex> lock(map_from_odom_mutex_);
  return map_from_odom_;
}

std::map<int, LoopClosure::MapKeyframe> LoopClosure::mapPoses() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<int, MapKeyframe> out;
  for (const auto& [id, T] : graph_.poses()) out[id] = {stamps_.at(id), T};
  return out;
}

std::vector<LoopClosureEdge> LoopClosure::closures() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<LoopClosureEdge> out;
  for (const auto& e : graph_.edges())
    if (e.loop) out.push_back({e.from, e.to, e.T_from_to, *graph_.pose(e.from), *graph_.pose(e.to)});
  return out;
}

LoopClosureStats LoopClosure::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  LoopClosureStats stats = stats_;
  stats.keyframes = static_cast<int>(graph_.poses().size());
  stats.accepted = static_cast<int>(graph_.loopClosures());
  return stats;
}

void LoopClosure::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  graph_.clear();
  odom_poses_.clear();
  travelled_.clear();
  stamps_.clear();
  newest_ = -1;
  stats_ = {};
  updateMapFromOdom();
}

}  // namespace cmhanet::odometry
