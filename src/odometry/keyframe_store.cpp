#include "cmhanet/odometry/keyframe_store.hpp"

#include <algorithm>

#include "cmhanet/registration/metrics.hpp"

namespace cmhanet::odometry {

void Keyframe::keepSource(const cmhanet::RgbdFrame& raw) {
  source = std::make_shared<const cmhanet::CompressedFrame>(cmhanet::CompressedFrame::compress(raw));
  appearance = cmhanet::describeAppearance(raw);
}

int KeyframeStore::add(Keyframe keyframe) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (keyframe.id < 0) keyframe.id = next_id_++;
  // A copy of the frame's clouds at most (about a millisecond), once per keyframe.
  if (older_ && !keyframes_.empty()) keyframes_.back().frame = older_(keyframes_.back().frame);
  keyframes_.push_back(std::move(keyframe));
  while (keyframes_.size() > capacity_) keyframes_.pop_front();
  return keyframes_.back().id;
}

std::optional<Keyframe> KeyframeStore::get(int id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& k : keyframes_)
    if (k.id == id) return k;
  return std::nullopt;
}

int KeyframeStore::reserveId() {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_id_++;
}

std::vector<Keyframe> KeyframeStore::nearestWithPose(const Eigen::Matrix4d& T_odom, size_t n) const {
  std::vector<std::pair<double, const Keyframe*>> ranked;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& k : keyframes_) {
    if (!k.T_odom_keyframe) continue;
    ranked.emplace_back(cmhanet::translationErrorM(*k.T_odom_keyframe, T_odom) +
                            0.01 * cmhanet::rotationErrorDeg(*k.T_odom_keyframe, T_odom),
                        &k);
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  if (n > 0 && ranked.size() > n) ranked.resize(n);
  std::vector<Keyframe> out;
  for (const auto& [score, k] : ranked) out.push_back(*k);
  return out;
}

size_t KeyframeStore::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return keyframes_.size();
}

void KeyframeStore::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  keyframes_.clear();
  next_id_ = 0;
}

}  // namespace cmhanet::odometry
