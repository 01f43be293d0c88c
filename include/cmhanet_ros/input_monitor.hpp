#pragma once
// Counts what arrives on each input topic and what the synchroniser makes of
// it, so the node can say *why* no frame comes through ("sync never fires").
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace cmhanet_ros {

class InputMonitor {
 public:
  void received(const std::string& topic, double stamp);
  void synchronised(double rgb_stamp, double depth_stamp);

  struct Window {
    std::map<std::string, long> counts;        ///< per topic, since the last window
    std::map<std::string, double> last_stamp;  ///< per topic, header stamp
    long synchronised = 0;
    double max_stamp_offset = 0.0;  ///< rgb - depth, seconds, in this window
  };
  /// Returns the counts since the last call and starts a new window.
  Window takeWindow();

  /// Empty when frames were synchronised; otherwise a diagnosis naming the
  /// silent topics or the stamp gap, and what to try.
  static std::string explainNoSync(const Window& window, const std::vector<std::string>& topics, bool approx_sync,
                                   double max_interval);

 private:
  std::mutex mutex_;
  Window window_;
};

}  // namespace cmhanet_ros
