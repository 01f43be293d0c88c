#include "cmhanet/odometry/loop_closure.hpp"

#include <algorithm>

#include "cmhanet/core/errors.hpp"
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
  odom_poses_[id] = T_odom;
  stamps_[id] = stamp;
  if (!stats_.localised) return;  // search() tries it against the loaded map
  if (newest_ < 0) {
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
  if (const auto keyframe = store_.get(id)) keepSource(id, *keyframe);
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

namespace {
// Prepared frames kept from sources: a few MB each (clouds, normals, FPFH).
constexpr size_t kPreparedKept = 32;
}  // namespace

std::shared_ptr<const cmhanet::PreparedFrame> LoopClosure::frameOf(int id) {
  if (id >= 0)
    if (const auto keyframe = store_.get(id)) return keyframe->frame;
  std::shared_ptr<const cmhanet::CompressedFrame> source;
  uint64_t generation = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (const auto it = prepared_.find(id); it != prepared_.end()) return it->second;
    if (id < 0) {
      if (const auto it = loaded_.find(id); it != loaded_.end()) source = it->second.frame;
    } else if (const auto it = sources_.find(id); it != sources_.end()) {
      source = it->second.frame;
    }
    generation = generation_;
  }
  if (!source) return nullptr;
  // Decoded and prepared outside the lock (with the network: tenths of a second).
  std::shared_ptr<const cmhanet::PreparedFrame> prepared;
  try {
    prepared = registrar_.forStorage(std::make_shared<const cmhanet::PreparedFrame>(
        registrar_.prepare(source->decompress("keyframe " + std::to_string(id < 0 ? -2 - id : id)))));
  } catch (const cmhanet::InputError&) {
    return nullptr;  // a keyframe the map holds but that cannot be prepared
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (generation == generation_ && prepared_.emplace(id, prepared).second) {
    prepared_order_.push_back(id);
    if (prepared_order_.size() > kPreparedKept) {
      prepared_.erase(prepared_order_.front());
      prepared_order_.pop_front();
    }
  }
  return prepared;
}

LoopSearch LoopClosure::localise(int id) {
  LoopSearch search;
  const auto current = store_.get(id);
  if (!current) return search;
  std::vector<int> candidates;
  uint64_t generation = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    generation = generation_;
    std::vector<std::pair<double, int>> ranked;
    for (const auto& [loaded_id, loaded] : loaded_)
      ranked.emplace_back(-cmhanet::appearanceSimilarity(current->appearance, loaded.appearance), loaded_id);
    std::stable_sort(ranked.begin(), ranked.end());
    for (const auto& [score, loaded_id] : ranked)
      if (static_cast<int>(candidates.size()) < options_.localise_candidates) candidates.push_back(loaded_id);
  }
  for (int loaded_id : candidates) {
    const auto frame = frameOf(loaded_id);
    if (!frame) continue;
    ++search.tried;
    const cmhanet::RegistrationResult result = registrar_.align(*current->frame, *frame);
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.localisation_attempts;
    if (!result.success || stats_.localised || generation != generation_ || !odom_poses_.count(id)) continue;
    // Placed as a relocalised keyframe is: a step from the map's keyframe it matched.
    graph_.addKeyframe(id, *graph_.pose(loaded_id) * result.T_target_source);
    graph_.addStep(loaded_id, id, result.T_target_source, closureCovariance());
    keepSource(id, *current);
    travelled_[id] = 0.0;
    newest_ = id;
    stats_.localised = true;
    stats_.localised_keyframe = id;
    stats_.localised_in = loaded_.at(loaded_id).id;
    search.localised = true;
    updateMapFromOdom();
    break;
  }
  return search;
}

LoopSearch LoopClosure::search(int id) {
  LoopSearch search;
  if (!options_.enabled) return search;
  if (!localised()) return localise(id);
  std::vector<int> candidates;
  uint64_t generation = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    generation = generation_;
    const auto pose = graph_.pose(id);
    if (!pose) return search;
    std::vector<std::pair<double, int>> ranked;
    for (const auto& [other, T_map_other] : graph_.poses()) {
      // A loaded keyframe is another session's: revisited whatever the path, its
      // search growing with the path since this session was localised.
      const bool loaded = loaded_.count(other) > 0;
      const double path = loaded ? travelled_[id] : std::abs(travelled_[id] - travelled_[other]);
      if (other == id || (!loaded && path < options_.min_travel_m)) continue;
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
    const auto candidate = frameOf(other);
    if (!candidate) continue;
    ++search.tried;
    cmhanet::RegistrationResult result = registrar_.align(*current->frame, *candidate);
    if (result.success) verified.emplace_back(other, std::move(result));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (generation != generation_) return search;  // reset or another map loaded meanwhile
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

void LoopClosure::keepSource(int id, const Keyframe& keyframe) {
  // Under mutex_. A keyframe where the map already has one (a place revisited,
  // a looped bag) adds nothing to it: the map's size follows the places seen,
  // not the time spent in them.
  if (!keyframe.source) return;
  const Eigen::Matrix4d T = *graph_.pose(id);
  const auto near = [&](int other) {
    return other != id && cmhanet::translationErrorM(*graph_.pose(other), T) < options_.map_keyframe_spacing_m &&
           cmhanet::rotationErrorDeg(*graph_.pose(other), T) < options_.map_keyframe_spacing_deg;
  };
  for (const auto& [other, source] : sources_)
    if (near(other)) return;
  for (const auto& [other, loaded] : loaded_)
    if (near(other)) return;
  sources_[id] = {keyframe.source, keyframe.appearance};
}

void LoopClosure::updateMapFromOdom() {
  const Eigen::Matrix4d T = newest_ < 0 ? Eigen::Matrix4d::Identity()
                                        : Eigen::Matrix4d(*graph_.pose(newest_) * odom_poses_.at(newest_).inverse());
  std::lock_guard<std::mutex> lock(map_from_odom_mutex_);
  map_from_odom_ = T;
  map_known_ = stats_.localised;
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

void LoopClosure::restartGraph() {
  ++generation_;
  graph_.clear();
  odom_poses_.clear();
  travelled_.clear();
  stamps_.clear();
  newest_ = -1;
  stats_ = {};
  sources_.clear();
  prepared_.clear();
  prepared_order_.clear();
  for (const auto& [id, loaded] : loaded_) {
    graph_.addKeyframe(id, loaded.T_map_keyframe, true);
    travelled_[id] = 0.0;
    stamps_[id] = loaded.stamp;
  }
  stats_.map_keyframes = static_cast<int>(loaded_.size());
  stats_.localised = loaded_.empty();
  updateMapFromOdom();
}

void LoopClosure::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  restartGraph();
}

bool LoopClosure::localised() const {
  std::lock_guard<std::mutex> lock(map_from_odom_mutex_);
  return map_known_;
}

void LoopClosure::loadMap(const SavedMap& map) {
  std::lock_guard<std::mutex> lock(mutex_);
  loadLocked(map);
}

void LoopClosure::keepMapAndRestart() {
  std::lock_guard<std::mutex> lock(mutex_);
  loadLocked(exportLocked(""));
}

void LoopClosure::loadLocked(const SavedMap& map) {
  loaded_.clear();
  loaded_edges_.clear();
  for (const SavedKeyframe& k : map.keyframes) loaded_[loadedId(k.id)] = k;
  for (PoseGraphEdge e : map.edges) {
    e.from = loadedId(e.from), e.to = loadedId(e.to);
    loaded_edges_.push_back(e);
  }
  restartGraph();
}

SavedMap LoopClosure::exportMap(const std::string& model_hash) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return exportLocked(model_hash);
}

SavedMap LoopClosure::exportLocked(const std::string& model_hash) const {
  SavedMap map;
  map.model_hash = model_hash;
  std::map<int, int> saved_id;  // graph id -> id in the saved map
  const auto keep = [&](int id, SavedKeyframe k) {
    k.id = static_cast<int>(map.keyframes.size());
    k.T_map_keyframe = *graph_.pose(id);
    saved_id[id] = k.id;
    map.keyframes.push_back(std::move(k));
  };
  for (auto it = loaded_.rbegin(); it != loaded_.rend(); ++it) keep(it->first, it->second);  // saved order
  for (const auto& [id, source] : sources_)
    if (graph_.hasKeyframe(id)) keep(id, {id, stamps_.at(id), {}, source.frame, source.appearance});
  for (const std::vector<PoseGraphEdge>* edges : {&loaded_edges_, &graph_.edges()})
    for (PoseGraphEdge e : *edges)
      if (saved_id.count(e.from) && saved_id.count(e.to)) {
        e.from = saved_id[e.from], e.to = saved_id[e.to];
        map.edges.push_back(e);
      }
  return map;
}

}  // namespace cmhanet::odometry
