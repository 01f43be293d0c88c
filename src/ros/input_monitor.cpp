#include "cmhanet_ros/input_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace cmhanet_ros {

void InputMonitor::received(const std::string& topic, double stamp) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++window_.counts[topic];
  window_.last_stamp[topic] = stamp;
}

void InputMonitor::synchronised(double rgb_stamp, double depth_stamp) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++window_.synchronised;
  window_.max_stamp_offset = std::max(window_.max_stamp_offset, std::abs(rgb_stamp - depth_stamp));
}

InputMonitor::Window InputMonitor::takeWindow() {
  std::lock_guard<std::mutex> lock(mutex_);
  Window out = std::move(window_);
  window_ = Window{};
  return out;
}

std::string InputMonitor::explainNoSync(const Window& window, const std::vector<std::string>& topics, bool approx_sync,
                                        double max_interval) {
  if (window.synchronised > 0) return "";
  std::ostringstream out;
  std::vector<std::string> silent;
  for (const auto& t : topics)
    if (!window.counts.count(t) || window.counts.at(t) == 0) silent.push_back(t);
  if (silent.size() == topics.size()) {
    out << "no message on any input (";
    for (size_t k = 0; k < topics.size(); ++k) out << (k ? ", " : "") << topics[k];
    out << "): check the remappings (rostopic list) and that the camera driver runs";
    return out.str();
  }
  if (!silent.empty()) {
    out << "no synchronised frame: ";
    for (size_t k = 0; k < silent.size(); ++k) out << (k ? ", " : "") << silent[k];
    out << (silent.size() == 1 ? " receives" : " receive") << " nothing while ";
    bool first = true;
    for (const auto& [topic, count] : window.counts) {
      out << (first ? "" : ", ") << topic << " got " << count;
      first = false;
    }
    out << "; check that topic's remapping (camera_info is published by the driver next to the image)";
    return out.str();
  }
  double lo = 1e300, hi = -1e300;
  for (const auto& [topic, stamp] : window.last_stamp) {
    lo = std::min(lo, stamp);
    hi = std::max(hi, stamp);
  }
  out << "all inputs arrive but none synchronise: latest stamps differ by up to " << (hi - lo) << " s";
  if (!approx_sync)
    out << "; exact sync needs identical stamps: set approx_sync:=true";
  else
    out << " (approx_sync_max_interval " << max_interval
        << " s); raise approx_sync_max_interval or sync_queue_size, or check use_sim_time when replaying a bag";
  return out.str();
}

}  // namespace cmhanet_ros
