#pragma once
// What the node does with a frame's stamp, decided in one place (ROS-free so it
// is tested without a roscore): a frame with stamp 0, the stamp of a frame
// already taken, or an older stamp is refused (tf would otherwise get a pose for
// the beginning of time, the same instant twice, or a past that is already
// published); when the clock itself jumped back (a bag started again or looped),
// or a stamp is more than that jump older than the last one while the clock is
// behind the last one too, the stream has restarted, and the node starts over
// from that frame. A frame of the run before that arrives after the jump (its
// stamp ahead of the new clock) is refused, and the restart waits for the next
// frame: one restart per jump.
#include <mutex>
#include <string>

namespace cmhanet_ros {

class StampPolicy {
 public:
  enum class Verdict { Accept, Restart, Zero, Duplicate, Older, BeforeRestart };

  /// `clock_jump` (s): how far the clock must go back to count as a restart.
  explicit StampPolicy(double clock_jump = 1.0) : clock_jump_(clock_jump) {}

  /// stamp: the frame's stamp; now: the node's clock at arrival (sim time in a replay).
  /// `previous`, when given, receives the last stamp taken before this call (for explain).
  Verdict check(double stamp, double now, double* previous = nullptr);
  /// Forget the last stamp (the ~reset service).
  void reset();

  static std::string explain(Verdict verdict, double stamp, double last);
  double lastStamp() const;

 private:
  mutable std::mutex mutex_;
  double clock_jump_;
  double last_stamp_ = -1.0;
  double last_now_ = -1.0;
  bool restart_pending_ = false;  ///< the clock jumped back on a frame of the run before
};

}  // namespace cmhanet_ros
