#include "cmhanet_ros/keyframe_store.hpp"

namespace cmhanet_ros {

int KeyframeStore::add(Keyframe keyframe) {
  std::lock_guard<std::mutex> lock(mutex_);
  keyframe.id = next_id_++;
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

std::vector<Keyframe> KeyframeStore::recentWithPose(size_t n) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Keyframe> out;
  for (auto it = keyframes_.rbegin(); it != keyframes_.rend() && out.size() < n; ++it)
    if (it->T_odom_keyframe) out.push_back(*it);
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

}  // namespace cmhanet_ros
