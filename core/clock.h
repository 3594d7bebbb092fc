#pragma once
#include "core/time.h"

namespace trigait::core {

/// This host's clock, as production code sees it. Real: the OS steady clock (core/os);
/// simulated: a host clock of netsim with offset and drift against true time.
/// Thread: read only from the thread of the event loop that owns it.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Returns this host's current time in nanoseconds. Monotonic, never steps backward.
  virtual TimeNs NowNs() const = 0;
};

}  // namespace trigait::core
