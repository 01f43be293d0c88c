#pragma once
// Wall time of a stage, for the per-stage timings every tool and the node report.
#include <chrono>

namespace cmhanet {

using Clock = std::chrono::steady_clock;

/// Seconds from `start` to now.
inline double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace cmhanet
