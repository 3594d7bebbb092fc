#include "netsim/host_clock.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "netsim/simulator.h"

namespace trigait::netsim {
namespace {

core::TimeNs Clamp(core::TimeNs time_ns) {
  return std::clamp(time_ns, -HostClock::kTimeLimitNs, HostClock::kTimeLimitNs);
}

}  // namespace

core::ConfigProblems ClockConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("offset_ms", offset_ms, -1e9, 1e9)
      .Range("drift_ppm", drift_ppm, -1e5, 1e5)
      .Range("read_granularity_us", read_granularity_us, 0.0, 1e9)
      .Range("wakeup_latency_us_mean", wakeup_latency_us_mean, 0.0, 1e9)
      .Range("wakeup_latency_us_std", wakeup_latency_us_std, 0.0, 1e9)
      .Range("timer_tick_us", timer_tick_us, 0.0, 1e9)
      .Range("stall_pct", stall_pct, 0.0, 100.0)
      .Range("stall_ms_mean", stall_ms_mean, 0.0, 1e6)
      .Range("stall_ms_std", stall_ms_std, 0.0, 1e6)
      .Range("coarse_timer_tick_us", coarse_timer_tick_us, 0.0, 1e9)
      .Range("coarse_tick_pct", coarse_tick_pct, 0.0, 100.0)
      .Range("coarse_tick_period_s", coarse_tick_period_s, 0.0, 1e6);
  check.Require(!(coarse_tick_pct > 0.0 && coarse_tick_period_s <= 0.0), "coarse_tick_period_s",
                "a share of coarse ticks (coarse_tick_pct > 0) needs a period > 0");
  check.Require(!(coarse_tick_pct > 0.0 && coarse_timer_tick_us <= 0.0), "coarse_timer_tick_us",
                "a share of coarse ticks (coarse_tick_pct > 0) needs the coarse tick > 0");
  // A log-normal with a spread needs a mean (lognormal.h).
  check.Require(!(stall_ms_mean == 0.0 && stall_ms_std > 0.0), "stall_ms_std",
                "a spread (> 0) needs stall_ms_mean > 0");
  check.Require(!(wakeup_latency_us_mean == 0.0 && wakeup_latency_us_std > 0.0),
                "wakeup_latency_us_std", "a spread (> 0) needs wakeup_latency_us_mean > 0");
  return check.problems();
}

void ClockConfig::Validate() const { core::ThrowIfInvalid("netsim::ClockConfig", Problems()); }

core::TimeNs FloorToStep(core::TimeNs time_ns, core::TimeNs step_ns) {
  const core::TimeNs remainder = ((time_ns % step_ns) + step_ns) % step_ns;
  return time_ns - remainder;
}

core::TimeNs CeilToStep(core::TimeNs time_ns, core::TimeNs step_ns) {
  const core::TimeNs floor = FloorToStep(time_ns, step_ns);
  return floor == time_ns ? floor : floor + step_ns;
}

HostClock::HostClock(const Simulator& simulator, const ClockConfig& config)
    : simulator_(simulator), config_(config) {
  config_.Validate();
  offset_ns_ = core::MsToNs(config_.offset_ms);
  rate_error_ = config_.drift_ppm * 1e-6;
  granularity_ns_ = std::max<core::TimeNs>(1, std::llround(config_.read_granularity_us * 1e3));
  host_limit_high_ns_ = TrueToHost(kTimeLimitNs);
  host_limit_low_ns_ = TrueToHost(-kTimeLimitNs);
}

core::TimeNs HostClock::NowTrueNs() const { return simulator_.now_ns(); }

core::TimeNs HostClock::TrueToHost(core::TimeNs true_time_ns) const {
  // offset + t + round(t * drift): the drift term is at most 1e17 within the clamp, so the
  // double product is exact to well below a ns and nothing overflows.
  const core::TimeNs t = Clamp(true_time_ns);
  return offset_ns_ + t + std::llround(static_cast<double>(t) * rate_error_);
}

core::TimeNs HostClock::HostToTrue(core::TimeNs host_time_ns) const {
  // Outside the range the model covers: clamp.
  if (host_time_ns >= host_limit_high_ns_) return kTimeLimitNs;
  if (host_time_ns <= host_limit_low_ns_) return -kTimeLimitNs;
  // Estimate t = (h - offset) / (1 + drift) in double, then step to the exact answer: the
  // smallest integer t with TrueToHost(t) >= h. TrueToHost is non-decreasing (slope
  // 1 + drift > 0), and the estimate is within a few ns, so the loops run a step or two.
  const double estimate =
      (static_cast<double>(host_time_ns) - static_cast<double>(offset_ns_)) / (1.0 + rate_error_);
  core::TimeNs t = Clamp(std::llround(estimate));
  while (t < kTimeLimitNs && TrueToHost(t) < host_time_ns) ++t;
  while (t > -kTimeLimitNs && TrueToHost(t - 1) >= host_time_ns) --t;
  return t;
}

core::TimeNs HostClock::ReadAt(core::TimeNs true_time_ns) const {
  const core::TimeNs host_ns = TrueToHost(true_time_ns);
  return granularity_ns_ == 1 ? host_ns : FloorToStep(host_ns, granularity_ns_);
}

core::TimeNs HostClock::FirstTrueTimeReading(core::TimeNs host_time_ns) const {
  // floor_g(host(t)) >= d  <=>  host(t) >= ceil_g(d), since multiples of g are the only
  // values a read takes.
  // Beyond the modelled range first, so rounding up cannot overflow.
  if (host_time_ns >= host_limit_high_ns_) return kTimeLimitNs;
  if (host_time_ns <= host_limit_low_ns_) return -kTimeLimitNs;
  return HostToTrue(granularity_ns_ == 1 ? host_time_ns
                                         : CeilToStep(host_time_ns, granularity_ns_));
}

}  // namespace trigait::netsim
