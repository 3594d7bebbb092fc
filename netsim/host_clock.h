#pragma once
// A simulated host's clock against the simulator's true time.
//   host_time = offset + (1 + drift_ppm * 1e-6) * true_time          (exact, integer ns)
//   NowNs()   = floor(host_time / granularity) * granularity          (what a read returns)
// A linear model: constant offset and constant frequency error, as a free-running crystal
// oscillator over a minute (PC crystals are within +/- 100 ppm, ~1 ppm per deg C; see
// ../shared/TIMING.md and the chrony FAQ). Faults make it piecewise linear: Step() sets the clock
// discontinuously (an administrator, a VM resumed, a wall clock set by another time service), and
// SetDriftPpm() changes the frequency error from now on (a thermal jump, a VM migrated to another
// host); each starts a new segment
//   host_time = host_start_k + (t - true_start_k) + round((t - true_start_k) * drift_k * 1e-6).
#include <cstdint>
#include <vector>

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

/// One host's clock: reads the simulator's true time through the (piecewise) linear model above.
/// Monotonic unless stepped backward by Step(). Thread: the simulator's.
class HostClock final : public core::Clock {
 public:
  /// The largest |true time| or |host time| the conversions handle, in ns (~31.7 years);
  /// times beyond are clamped to it (e.g. a "never" deadline of INT64_MAX).
  static constexpr core::TimeNs kTimeLimitNs = 1'000'000'000'000'000'000;

  /// Validates `config` (std::invalid_argument). `simulator` must outlive the clock.
  HostClock(const Simulator& simulator, const ClockConfig& config);

  /// This host's time now, with the read granularity applied.
  core::TimeNs NowNs() const override { return ReadAt(NowTrueNs()); }

  /// How often Step() set this clock (core::Clock: what the OS reports).
  std::uint64_t step_count() const override { return step_count_; }

  /// The exact host time at a true time: offset + true + round(true * drift), no granularity
  /// (in the segment that true time lies in).
  core::TimeNs TrueToHost(core::TimeNs true_time_ns) const;
  /// The inverse of TrueToHost, rounded up: the smallest true time whose host time is >=
  /// `host_time_ns`. So TrueToHost(HostToTrue(h)) >= h (never early) and it is the first such.
  /// After steps, within the latest segment whose host times reach `host_time_ns` (a host time
  /// in the gap of a forward step: the step's instant).
  core::TimeNs HostToTrue(core::TimeNs host_time_ns) const;

  /// Sets the clock `step_ns` ahead (negative: back) at the current true time. Its loop must
  /// be told (Host::StepClock does both).
  void Step(core::TimeNs step_ns);
  /// From the current true time on, the clock's frequency error is `drift_ppm` (|drift| < 1e5).
  /// Throws std::invalid_argument out of range.
  void SetDriftPpm(double drift_ppm);
  /// The frequency error in force now, ppm.
  double drift_ppm_now() const { return segments_.back().rate_error * 1e6; }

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
  // One linear piece of the model, from true_start_ns on (the first: from -kTimeLimitNs, with
  // the configuration's offset as its host time at true time 0).
  struct Segment {
    core::TimeNs true_start_ns = 0;
    core::TimeNs host_start_ns = 0;  // exact host time at true_start_ns (segment 0: the offset)
    double rate_error = 0.0;         // drift_ppm * 1e-6
  };
  // The host time at true time `t` on segment `k` (t clamped to the modelled range).
  core::TimeNs SegmentTrueToHost(std::size_t k, core::TimeNs t) const;
  // The smallest true time on segment k (>= its start) whose host time is >= h.
  core::TimeNs SegmentHostToTrue(std::size_t k, core::TimeNs h) const;
  // A new segment from now on, `step_ns` ahead of where the current one is, with `rate_error`.
  void StartSegment(core::TimeNs step_ns, double rate_error);

  const Simulator& simulator_;
  ClockConfig config_;
  std::vector<Segment> segments_;
  std::uint64_t step_count_ = 0;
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
