#pragma once
#include <cstdint>

#include "core/time.h"

namespace trigait::core {

/// This host's clock, as production code sees it. Real: the OS steady clock (core/os);
/// simulated: a host clock of netsim with offset and drift against true time.
/// Thread: read only from the thread of the event loop that owns it.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Returns this host's current time in nanoseconds. Monotonic, never steps backward, unless
  /// the clock is set (step_count() then counts it).
  virtual TimeNs NowNs() const = 0;
  /// How many times this clock has been set discontinuously (stepped, forward or back) since it
  /// was made: what an OS reports to a process (Linux: a timerfd with TFD_TIMER_CANCEL_ON_SET
  /// fails with ECANCELED; Windows: WM_TIMECHANGE). The steady clock is never set: 0.
  virtual std::uint64_t step_count() const { return 0; }
};

}  // namespace trigait::core
