#pragma once
#include <cstdint>
#include <functional>

#include "core/clock.h"

namespace trigait::core {

/// Identifies a pending timer of one EventLoop; 0 is never a valid id.
using TimerId = std::uint64_t;

/// Timers and callbacks on one thread. Production code never sleeps: it asks the loop to call
/// it back. Real: a poll() loop on the steady clock (core/os); simulated: one host's view of
/// netsim's discrete-event loop. All callbacks run on the loop's one thread, one at a time.
class EventLoop {
 public:
  virtual ~EventLoop() = default;

  /// The clock the timers of this loop are on.
  virtual const Clock& clock() const = 0;

  /// Calls `callback` once, not before clock().NowNs() reaches `deadline_ns` (a time on this
  /// loop's clock). Like a real OS timer it may fire late, never early. A deadline in the past
  /// fires as soon as possible. Timers with equal deadlines fire in the order they were added.
  virtual TimerId CallAt(TimeNs deadline_ns, std::function<void()> callback) = 0;

  /// Cancels a pending timer. Returns false if it already fired, was cancelled, or is unknown.
  virtual bool Cancel(TimerId timer_id) = 0;

  /// Calls `callback` once after `delay_ns` on this loop's clock.
  TimerId CallAfter(TimeNs delay_ns, std::function<void()> callback) {
    return CallAt(clock().NowNs() + delay_ns, std::move(callback));
  }
};

}  // namespace trigait::core
