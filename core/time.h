#pragma once
// Time inside trigait: int64 nanoseconds everywhere; seconds as double only at the edges
// (files, command line).
#include <cmath>
#include <cstdint>

namespace trigait::core {

/// A time or a duration in nanoseconds. Which clock a time is read on is part of its name
/// (host_time_ns, true_time_ns, synced_time_ns).
using TimeNs = std::int64_t;

inline constexpr TimeNs kNsPerUs = 1'000;
inline constexpr TimeNs kNsPerMs = 1'000'000;
inline constexpr TimeNs kNsPerS = 1'000'000'000;

/// Converts nanoseconds to seconds (for output only).
constexpr double NsToSeconds(TimeNs time_ns) { return static_cast<double>(time_ns) * 1e-9; }
/// Converts nanoseconds to milliseconds (for output only).
constexpr double NsToMs(TimeNs time_ns) { return static_cast<double>(time_ns) * 1e-6; }
/// Converts seconds (from a file or the command line) to nanoseconds, rounding to nearest.
inline TimeNs SecondsToNs(double time_s) { return std::llround(time_s * 1e9); }
/// Converts milliseconds to nanoseconds, rounding to nearest.
inline TimeNs MsToNs(double time_ms) { return std::llround(time_ms * 1e6); }

}  // namespace trigait::core
