#include "core/os/steady_clock.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace trigait::core::os {

SteadyClock::SteadyClock(TimeNs offset_ns, double drift_ppm)
    : offset_ns_(offset_ns), drift_ppm_(drift_ppm) {
  if (!std::isfinite(drift_ppm) || std::abs(drift_ppm) >= 1e5) {
    throw std::invalid_argument("SteadyClock: drift_ppm must be finite and within +/-1e5, got " +
                                std::to_string(drift_ppm));
  }
}

SteadyClock SteadyClock::RealtimeAligned(TimeNs extra_offset_ns, double drift_ppm) {
  static_cast<void>(SteadyClock(0, drift_ppm));  // validates the drift
  // Chosen so that NowNs() now reads realtime + extra: offset = real - raw - drift raw + extra.
  const TimeNs raw_ns = RawSteadyNs();
  const TimeNs real_ns = RawRealtimeNs();
  const TimeNs drift_ns = std::llround(drift_ppm * 1e-6 * static_cast<double>(raw_ns));
  return SteadyClock(real_ns - raw_ns - drift_ns + extra_offset_ns, drift_ppm);
}

TimeNs SteadyClock::RawSteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

TimeNs SteadyClock::RawRealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

TimeNs SteadyClock::FromRawSteadyNs(TimeNs raw_steady_ns) const {
  // The drift term separately: raw itself does not fit a double's 53 bits exactly after ~104
  // days of uptime, the small correction does.
  if (drift_ppm_ == 0.0) return offset_ns_ + raw_steady_ns;
  const double correction_ns = drift_ppm_ * 1e-6 * static_cast<double>(raw_steady_ns);
  return offset_ns_ + raw_steady_ns + std::llround(correction_ns);
}

TimeNs SteadyClock::NowNs() const { return FromRawSteadyNs(RawSteadyNs()); }

}  // namespace trigait::core::os
