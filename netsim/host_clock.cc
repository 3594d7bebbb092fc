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
  segments_.push_back(
      Segment{-kTimeLimitNs, core::MsToNs(config_.offset_ms), config_.drift_ppm * 1e-6});
  granularity_ns_ = std::max<core::TimeNs>(1, std::llround(config_.read_granularity_us * 1e3));
  host_limit_high_ns_ = TrueToHost(kTimeLimitNs);
  host_limit_low_ns_ = TrueToHost(-kTimeLimitNs);
}

core::TimeNs HostClock::NowTrueNs() const { return simulator_.now_ns(); }

core::TimeNs HostClock::SegmentTrueToHost(std::size_t k, core::TimeNs true_time_ns) const {
  // Segment 0: offset + t + round(t * drift); the drift term is at most 1e17 within the clamp,
  // so the double product is exact to well below a ns and nothing overflows. Later segments
  // the same, from their start.
  const Segment& segment = segments_[k];
  const core::TimeNs t = Clamp(true_time_ns);
  const core::TimeNs since = k == 0 ? t : t - segment.true_start_ns;
  return segment.host_start_ns + since +
         std::llround(static_cast<double>(since) * segment.rate_error);
}

core::TimeNs HostClock::TrueToHost(core::TimeNs true_time_ns) const {
  // The segment the time lies in: the last one starting at or before it.
  std::size_t k = segments_.size() - 1;
  while (k > 0 && segments_[k].true_start_ns > true_time_ns) --k;
  return SegmentTrueToHost(k, true_time_ns);
}

core::TimeNs HostClock::SegmentHostToTrue(std::size_t k, core::TimeNs host_time_ns) const {
  // Estimate t = start + (h - host_start) / (1 + drift) in double, then step to the exact
  // answer: the smallest integer t with host(t) >= h. host(t) is non-decreasing on a segment
  // (slope 1 + drift > 0), and the estimate is within a few ns, so the loops run a step or two.
  const Segment& segment = segments_[k];
  const core::TimeNs origin = k == 0 ? 0 : segment.true_start_ns;
  const core::TimeNs low = k == 0 ? -kTimeLimitNs : segment.true_start_ns;
  const double estimate =
      static_cast<double>(origin) +
      (static_cast<double>(host_time_ns) - static_cast<double>(segment.host_start_ns)) /
          (1.0 + segment.rate_error);
  core::TimeNs t = std::clamp(Clamp(static_cast<core::TimeNs>(std::clamp(estimate, -1e18, 1e18))),
                              low, kTimeLimitNs);
  while (t < kTimeLimitNs && SegmentTrueToHost(k, t) < host_time_ns) ++t;
  while (t > low && SegmentTrueToHost(k, t - 1) >= host_time_ns) --t;
  return t;
}

core::TimeNs HostClock::HostToTrue(core::TimeNs host_time_ns) const {
  // Outside the range the model covers: clamp.
  if (host_time_ns >= host_limit_high_ns_) return kTimeLimitNs;
  if (host_time_ns <= host_limit_low_ns_) return -kTimeLimitNs;
  // The latest segment whose host times reach h: within it, or (h in the gap a forward step
  // jumped over) at the next segment's start.
  for (std::size_t k = segments_.size(); k-- > 0;) {
    if (k > 0 && host_time_ns < segments_[k].host_start_ns) continue;
    const bool last = k + 1 == segments_.size();
    if (!last) {
      const core::TimeNs next_start = segments_[k + 1].true_start_ns;
      if (SegmentTrueToHost(k, next_start - 1) < host_time_ns) return next_start;
    }
    return SegmentHostToTrue(k, host_time_ns);
  }
  return SegmentHostToTrue(0, host_time_ns);
}

void HostClock::StartSegment(core::TimeNs step_ns, double rate_error) {
  // From now on: where the clock is now (exact), plus the step.
  const core::TimeNs now = NowTrueNs();
  const core::TimeNs host_now = TrueToHost(now);
  // A segment starting at the same instant as the last replaces it (its start stays).
  if (segments_.size() > 1 && segments_.back().true_start_ns == now) {
    segments_.back().host_start_ns += step_ns;
    segments_.back().rate_error = rate_error;
    return;
  }
  segments_.push_back(Segment{now, host_now + step_ns, rate_error});
}

void HostClock::Step(core::TimeNs step_ns) {
  if (std::abs(step_ns) > kTimeLimitNs / 2) {
    throw std::invalid_argument("netsim::HostClock::Step: a step of " + std::to_string(step_ns) +
                                " ns is beyond the modelled range");
  }
  StartSegment(step_ns, segments_.back().rate_error);
  ++step_count_;
}

void HostClock::SetDriftPpm(double drift_ppm) {
  if (!std::isfinite(drift_ppm) || std::abs(drift_ppm) >= 1e5) {
    throw std::invalid_argument("netsim::HostClock::SetDriftPpm: " + std::to_string(drift_ppm) +
                                " ppm is not in (-1e5, 1e5)");
  }
  StartSegment(0, drift_ppm * 1e-6);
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
