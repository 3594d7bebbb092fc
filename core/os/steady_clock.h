#pragma once
// The real host clock: CLOCK_MONOTONIC (std::chrono::steady_clock on Linux), optionally offset
// and skewed for tests that need a real clock that disagrees with another host's.
#include "core/clock.h"

namespace trigait::core::os {

/// This host's monotonic clock, with an optional offset and rate error:
///   NowNs() = offset_ns + raw + round(drift_ppm * 1e-6 * raw),
/// where raw is std::chrono::steady_clock's time since its epoch (boot, on Linux) in ns.
/// With offset_ns = 0 and drift_ppm = 0 it is the plain steady clock. Immutable, so safe to read
/// from any thread.
class SteadyClock : public Clock {
 public:
  /// A clock `offset_ns` ahead of the steady clock, running `drift_ppm` parts per million fast.
  /// Throws std::invalid_argument if drift_ppm is not finite or not in (-1e5, 1e5) (a clock
  /// that would run backward or more than 10 % off is a configuration error).
  explicit SteadyClock(TimeNs offset_ns = 0, double drift_ppm = 0.0);

  /// The current time on this clock, ns. Monotonic (never decreases).
  TimeNs NowNs() const override;

  /// A steady clock that reads the realtime clock's time (ns since 1970: what NTP servers
  /// serve) when made, plus `extra_offset_ns`, and runs `drift_ppm` fast from then on: monotonic,
  /// never stepped, in the time base of the realtime clock (for NTP with real servers). Throws
  /// as the constructor.
  static SteadyClock RealtimeAligned(TimeNs extra_offset_ns = 0, double drift_ppm = 0.0);

  /// Maps a raw steady-clock reading (RawSteadyNs) to this clock's time base.
  TimeNs FromRawSteadyNs(TimeNs raw_steady_ns) const;

  /// The raw std::chrono::steady_clock time, ns since its epoch.
  static TimeNs RawSteadyNs();
  /// The raw std::chrono::system_clock time (CLOCK_REALTIME), ns since 1970. Can step.
  static TimeNs RawRealtimeNs();

  TimeNs offset_ns() const { return offset_ns_; }
  double drift_ppm() const { return drift_ppm_; }

 private:
  TimeNs offset_ns_;
  double drift_ppm_;
};

}  // namespace trigait::core::os
