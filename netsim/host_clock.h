#pragma once
// A simulated host's clock against the simulator's true time.
//   host_time = offset + (1 + drift_ppm * 1e-6) * true_time          (exact, integer ns)
//   NowNs()   = floor(host_time / granularity) * granularity          (what a read returns)
// A linear model: constant offset and constant frequency error, as a free-running crystal
// oscillator over a minute (PC crystals are within +/- 100 ppm, ~1 ppm per deg C; see
// ../shared/TIMING.md and the chrony FAQ).
#include "core/clock.h"
#include "core/config_check.h"
#include "core/time.h"

namespace trigait::netsim {

class Simulator;

/// How one host's clock and timers behave. Plain configuration, every field defaulted.
struct ClockConfig {
  /// Host time minus true time at true time 0, in ms. |offset| <= 1e9 ms.
  double offset_ms = 0.0;
  /// Frequency error in parts per million (+100 = gains 100 us per second). |drift| <= 1e5.
  double drift_ppm = 0.0;
  /// Clock reads are floored to this step in us (0 = exact to the ns).
  double read_granularity_us = 0.0;
  /// Timers fire late by a log-normal latency with this mean and std in us (0, 0 = on time).
  /// Applied whenever the loop has to sleep until a timer (not to a timer already due).
  double wakeup_latency_us_mean = 0.0;
  double wakeup_latency_us_std = 0.0;
  /// Timer deadlines are rounded up to a multiple of this tick in us on the host clock, like a
  /// tick-based OS timer (Windows: 15625 by default, ~1000 after timeBeginPeriod(1)); 0 = none.
  double timer_tick_us = 0.0;
  /// Rare heavy-tailed stalls (another process hogging the core, a page fault): with this
  /// probability in percent per sleep, the wake-up is late by a further log-normal stall with
  /// this mean and std in ms (0 = never). E.g. 1 %, 3 ms, 5 ms for a loaded 2-core VM, whose
  /// p99 wake-up latency is 3-21 ms (../shared/TIMING.md).
  double stall_pct = 0.0;
  double stall_ms_mean = 0.0;
  double stall_ms_std = 0.0;
  /// Windows' global timer resolution, which other processes change (TIMING.md): for
  /// coarse_tick_pct percent of the time, in periods of exponentially distributed length with
  /// mean coarse_tick_period_s, timers are armed on this coarser tick in us (15625: the default
  /// tick when no process holds timeBeginPeriod(1)) instead of timer_tick_us. 0 = never.
  double coarse_timer_tick_us = 0.0;
  double coarse_tick_pct = 0.0;
  double coarse_tick_period_s = 0.0;
  /// The receive time of a datagram is read by the loop when it handles it, as without kernel
  /// timestamps (the paper's C# server): a datagram that arrives while the loop is busy
  /// (HostEventLoop::BusyFor) waits, and is stamped, when the loop is free. False: the arrival
  /// time (a kernel timestamp), busy or not.
  bool receive_stamp_in_loop = false;

  /// Every field finite and in its range; a spread only with a mean.
  core::ConfigProblems Problems() const;
  /// Throws std::invalid_argument naming the first of Problems().
  void Validate() const;
};

/// One host's clock: reads the simulator's true time through the linear model above.
/// Monotonic (never steps backward). Thread: the simulator's.
class HostClock final : public core::Clock {
 public:
  /// The largest |true time| or |host time| the conversions handle, in ns (~31.7 years);
  /// times beyond are clamped to it (e.g. a "never" deadline of INT64_MAX).
  static constexpr core::TimeNs kTimeLimitNs = 1'000'000'000'000'000'000;

  /// Validates `config` (std::invalid_argument). `simulator` must outlive the clock.
  HostClock(const Simulator& simulator, const ClockConfig& config);

  /// This host's time now, with the read granularity applied.
  core::TimeNs NowNs() const override { return ReadAt(NowTrueNs()); }

  /// The exact host time at a true time: offset + true + round(true * drift), no granularity.
  core::TimeNs TrueToHost(core::TimeNs true_time_ns) const;
  /// The inverse of TrueToHost, rounded up: the smallest true time whose host time is >=
  /// `host_time_ns`. So TrueToHost(HostToTrue(h)) >= h (never early) and it is the first such.
  core::TimeNs HostToTrue(core::TimeNs host_time_ns) const;

  /// What NowNs() returns at `true_time_ns` (granularity applied).
  core::TimeNs ReadAt(core::TimeNs true_time_ns) const;
  /// The first true time at which NowNs() >= `host_time_ns`: the moment a timer with that
  /// deadline may fire at the earliest.
  core::TimeNs FirstTrueTimeReading(core::TimeNs host_time_ns) const;

  const ClockConfig& config() const { return config_; }
  /// The read granularity in ns (1 = exact).
  core::TimeNs read_granularity_ns() const { return granularity_ns_; }

 private:
  core::TimeNs NowTrueNs() const;

  const Simulator& simulator_;
  ClockConfig config_;
  core::TimeNs offset_ns_;
  double rate_error_;  // drift_ppm * 1e-6
  core::TimeNs granularity_ns_;
  // TrueToHost(+/- kTimeLimitNs): the host times beyond which the conversions clamp.
  core::TimeNs host_limit_high_ns_ = 0;
  core::TimeNs host_limit_low_ns_ = 0;
};

/// Rounds `time_ns` down to a multiple of `step_ns` (> 0), correctly for negative times.
core::TimeNs FloorToStep(core::TimeNs time_ns, core::TimeNs step_ns);
/// Rounds `time_ns` up to a multiple of `step_ns` (> 0), correctly for negative times.
core::TimeNs CeilToStep(core::TimeNs time_ns, core::TimeNs step_ns);

}  // namespace trigait::netsim
