#include "cmhanet_ros/stamp_policy.hpp"

#include <cstdio>

namespace cmhanet_ros {

StampPolicy::Verdict StampPolicy::check(double stamp, double now, double* previous) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (previous) *previous = last_stamp_;
  const bool clock_went_back = last_now_ >= 0.0 && now < last_now_ - clock_jump_;
  // The replayed frames are older than the last stamp taken while the clock is
  // too: a restart, not frames out of order (a live clock is never behind a
  // stamp it has taken).
  const bool replayed_past = last_stamp_ >= 0.0 && stamp < last_stamp_ - clock_jump_ && now > 0.0 && now < last_stamp_;
  last_now_ = now;
  if (stamp <= 0.0) return Verdict::Zero;
  if (clock_went_back && stamp > now + clock_jump_) {
    // A frame of the run before, handled after the jump: the new run starts with the next frame.
    restart_pending_ = true;
    last_stamp_ = -1.0;
    return Verdict::BeforeRestart;
  }
  if (clock_went_back || replayed_past || restart_pending_) {
    restart_pending_ = false;
    last_stamp_ = stamp;
    return Verdict::Restart;
  }
  if (last_stamp_ >= 0.0 && stamp == last_stamp_) return Verdict::Duplicate;
  if (last_stamp_ >= 0.0 && stamp < last_stamp_) return Verdict::Older;
  last_stamp_ = stamp;
  return Verdict::Accept;
}

void StampPolicy::reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  last_stamp_ = -1.0;
  restart_pending_ = false;
}

double StampPolicy::lastStamp() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_stamp_;
}

std::string StampPolicy::explain(Verdict verdict, double stamp, double last) {
  char text[200];
  switch (verdict) {
    case Verdict::Zero:
      return "rgb/image.header.stamp is 0: the driver sets no time; such a frame is refused (no pose can be "
             "published for it)";
    case Verdict::Duplicate:
      std::snprintf(text, sizeof text, "stamp %.6f was already processed; the repeated frame is refused", stamp);
      return text;
    case Verdict::Older:
      std::snprintf(text, sizeof text,
                    "stamp %.6f is %.3f s older than the last frame taken (%.6f); frames arriving out of order are "
                    "refused",
                    stamp, last - stamp, last);
      return text;
    case Verdict::Restart:
      return "the clock jumped back (a replay restarted?): tracking starts over from this frame";
    case Verdict::BeforeRestart:
      std::snprintf(text, sizeof text,
                    "stamp %.6f is from before the clock jumped back (a replay restarted?); the frame is refused and "
                    "tracking starts over from the next one",
                    stamp);
      return text;
    case Verdict::Accept:
      break;
  }
  return "";
}

}  // namespace cmhanet_ros
