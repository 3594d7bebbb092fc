#include "rig/clock_sync.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace trigait::rig {
core::ConfigProblems ClockSyncConfig::Problems() const {
  core::ConfigCheck check;
  // The exchanges a client sends.
  check.IntRange("burst_count", burst_count, 1, 1000)
      .Require(burst_count >= min_samples, "burst_count",
               "must be at least min_samples (" + std::to_string(min_samples) +
                   "): a shorter burst cannot synchronize the client, which would wait for " +
                   "the polls")
      .Range("burst_interval_ms", burst_interval_ms, 0.1, 10000.0)
      .Range("poll_interval_s", poll_interval_s, 0.01, 3600.0);
  // The estimator's window and filter.
  check.IntRange("window_size", window_size, 2, 4096)
      .Require(window_size >= min_samples, "window_size",
               "must be at least min_samples (" + std::to_string(min_samples) + "), got " +
                   std::to_string(window_size))
      .IntRange("min_samples", min_samples, 1, 4096)
      .Range("reject_excess_factor", reject_excess_factor, 0.0, 1e6)
      .Range("reject_excess_floor_ms", reject_excess_floor_ms, 0.0, 1e6)
      .Range("weight_floor_us", weight_floor_us, 1e-3, 1e9)
      .Range("min_drift_span_s", min_drift_span_s, 0.0, 1e6)
      .Range("max_drift_standard_error_ppm", max_drift_standard_error_ppm, 0.0, 1e6)
      .Range("offset_only_window_s", offset_only_window_s, 0.0, 1e6)
      .Range("max_drift_ppm", max_drift_ppm, 0.0, 99999.0)
      .Range("step_threshold_ms", step_threshold_ms, 0.0, 1e9)
      .IntRange("step_after_samples", step_after_samples, 1, window_size);
  return check.problems();
}

ClockSyncEstimator::ClockSyncEstimator(ClockSyncConfig config) : config_(config) {
  core::ThrowIfInvalid("clock sync", config_.Problems());
}

bool ClockSyncEstimator::AddSample(core::TimeNs t1, core::TimeNs t2, core::TimeNs t3,
                                   core::TimeNs t4) {
  // Impossible exchanges: time running backward on either host, or a negative round trip. The
  // differences are formed in unsigned arithmetic so that garbage timestamps cannot overflow.
  const auto diff = [](core::TimeNs a, core::TimeNs b) {
    return static_cast<core::TimeNs>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
  };
  constexpr core::TimeNs kMaxSpanNs = 1000 * core::kNsPerS;  // one exchange takes < 1000 s
  const core::TimeNs round_trip = diff(t4, t1);
  const core::TimeNs hold = diff(t3, t2);
  if (t4 < t1 || t3 < t2 || round_trip > kMaxSpanNs || hold > kMaxSpanNs || hold > round_trip) {
    ++rejected_;
    return false;
  }
  const core::TimeNs up = diff(t2, t1);
  const core::TimeNs down = diff(t4, t3);
  // Offsets beyond +/- 10 years are garbage (and would overflow the differences below).
  constexpr core::TimeNs kMaxOffsetNs = 315'576'000LL * core::kNsPerS;
  if (up > kMaxOffsetNs || up < -kMaxOffsetNs || down > kMaxOffsetNs || down < -kMaxOffsetNs) {
    ++rejected_;
    return false;
  }

  // Eq. 5-6: twice the offset, and the delay, exactly in integer nanoseconds.
  Sample sample;
  sample.offset2_ns = up - down;
  sample.delay_ns = round_trip - hold;
  sample.mid_host_ns = t1 + round_trip / 2;
  last_delay_ns_ = sample.delay_ns;
  last_offset_ns_ = sample.offset2_ns / 2;
  if (!has_base_) {
    has_base_ = true;
    base_offset_ns_ = sample.offset2_ns / 2;
    ref_host_ns_ = sample.mid_host_ns;
    a_ns_ = 0.5 * static_cast<double>(sample.offset2_ns - 2 * base_offset_ns_);
    drift_ = 0.0;
  }

  // The delay filter, over the window including this sample.
  const DelayFilter filter = MakeDelayFilter(sample.delay_ns);
  const bool low_delay = static_cast<double>(sample.delay_ns) <= filter.threshold_ns;

  // The step detector: a low-delay sample far from the current model. Before the model has its
  // drift, an untracked drift may put a sample up to max_drift_ppm times its distance from the
  // model's reference off the offset-only model (1000 ppm: 1 ms a second): no step, and
  // restarting for it would never let the drift be fitted.
  if (synchronized_ && low_delay) {
    const double predicted =
        a_ns_ + drift_ * static_cast<double>(sample.mid_host_ns - ref_host_ns_);
    const double measured = 0.5 * static_cast<double>(sample.offset2_ns - 2 * base_offset_ns_);
    const double drift_allowance_ns =
        drift_fitted_ ? 0.0
                      : config_.max_drift_ppm * 1e-6 *
                            std::abs(static_cast<double>(sample.mid_host_ns - ref_host_ns_));
    const double step_ns =
        std::max(config_.step_threshold_ms * 1e6, 6.0 * filter.spread_ns) + drift_allowance_ns;
    sample.far = std::abs(measured - predicted) > step_ns;
    consecutive_far_ = sample.far ? consecutive_far_ + 1 : 0;
  }

  // Slide the window.
  window_.push_back(sample);
  while (window_.size() > static_cast<std::size_t>(config_.window_size)) window_.pop_front();
  if (consecutive_far_ >= config_.step_after_samples) Restart();
  Fit();
  if (low_delay && !sample.far) {
    ++accepted_;
  } else {
    ++rejected_;
  }
  return low_delay && !sample.far;
}

ClockSyncEstimator::DelayFilter ClockSyncEstimator::MakeDelayFilter(core::TimeNs extra_ns) const {
  // The low-delay end of the window: its minimum and its lower quartile. Their gap measures
  // the ordinary jitter even when up to three quarters of the samples are congested.
  std::vector<double> delays;
  delays.reserve(window_.size() + 1);
  for (const Sample& s : window_) delays.push_back(static_cast<double>(s.delay_ns));
  if (extra_ns >= 0) delays.push_back(static_cast<double>(extra_ns));
  DelayFilter filter;
  if (delays.empty()) return filter;
  std::sort(delays.begin(), delays.end());
  const double lower_quartile_ns = delays[(delays.size() - 1) / 4];
  const double spread_ns = lower_quartile_ns - delays.front();
  filter.min_ns = delays.front();
  filter.spread_ns = spread_ns;
  filter.threshold_ns = lower_quartile_ns + std::max(config_.reject_excess_floor_ms * 1e6,
                                                     config_.reject_excess_factor * spread_ns);
  filter.weight_floor_ns = std::max(config_.weight_floor_us * 1e3, 0.5 * spread_ns);
  return filter;
}

void ClockSyncEstimator::Restart() {
  // Keep only the consecutive far samples: they describe the new clock relation.
  const std::size_t keep = static_cast<std::size_t>(consecutive_far_);
  while (window_.size() > keep) window_.pop_front();
  for (Sample& s : window_) s.far = false;
  base_offset_ns_ = window_.back().offset2_ns / 2;
  ref_host_ns_ = window_.back().mid_host_ns;
  synchronized_ = false;
  drift_fitted_ = false;
  consecutive_far_ = 0;
  ++restarts_;
}

void ClockSyncEstimator::Reset() {
  window_.clear();
  has_base_ = false;
  base_offset_ns_ = 0;
  ref_host_ns_ = 0;
  a_ns_ = 0.0;
  drift_ = 0.0;
  drift_fitted_ = false;
  synchronized_ = false;
  consecutive_far_ = 0;
  ++restarts_;
}

double ClockSyncEstimator::min_delay_ms() const {
  if (window_.empty()) return 0.0;
  core::TimeNs min_delay = window_.front().delay_ns;
  for (const Sample& s : window_) min_delay = std::min(min_delay, s.delay_ns);
  return core::NsToMs(min_delay);
}

void ClockSyncEstimator::Fit() {
  if (window_.empty()) return;
  // Select the low-delay samples of the window.
  const DelayFilter filter = MakeDelayFilter(-1);
  const double threshold_ns = filter.threshold_ns;
  const double floor_ns = filter.weight_floor_ns;
  const double min_delay = filter.min_ns;

  // Weighted means around the newest selected sample's midpoint.
  core::TimeNs ref = 0;
  bool have_ref = false;
  for (auto it = window_.rbegin(); it != window_.rend(); ++it) {
    if (!it->far && static_cast<double>(it->delay_ns) <= threshold_ns) {
      ref = it->mid_host_ns;
      have_ref = true;
      break;
    }
  }
  if (!have_ref) return;

  // The weighted least-squares line through the window's low-delay samples (weights from the
  // delay excess: a sample's offset error is at most half its delay). Its slope is the drift.
  auto weight = [&](const Sample& s) {
    const double half_excess = 0.5 * (static_cast<double>(s.delay_ns) - min_delay);
    return 1.0 / (half_excess * half_excess + floor_ns * floor_ns);
  };
  auto selected_sample = [&](const Sample& s, double oldest_x) {
    return !s.far && static_cast<double>(s.delay_ns) <= threshold_ns &&
           static_cast<double>(s.mid_host_ns - ref) >= oldest_x;
  };
  struct LineFit {
    double x_mean = 0.0, y_mean = 0.0, slope = 0.0, slope_se = 0.0, span = 0.0;
    int count = 0;
  };
  auto fit_line = [&](double oldest_x) {
    LineFit fit;
    double sw = 0.0, swx = 0.0, swy = 0.0;
    double x_min = std::numeric_limits<double>::infinity();
    double x_max = -x_min;
    for (const Sample& s : window_) {
      if (!selected_sample(s, oldest_x)) continue;
      const double w = weight(s);
      const double x = static_cast<double>(s.mid_host_ns - ref);
      sw += w;
      swx += w * x;
      swy += w * 0.5 * static_cast<double>(s.offset2_ns - 2 * base_offset_ns_);
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
      ++fit.count;
    }
    fit.x_mean = swx / sw;
    fit.y_mean = swy / sw;
    fit.span = x_max - x_min;
    double sxx = 0.0, sxy = 0.0;
    for (const Sample& s : window_) {
      if (!selected_sample(s, oldest_x)) continue;
      const double w = weight(s);
      const double dx = static_cast<double>(s.mid_host_ns - ref) - fit.x_mean;
      const double dy = 0.5 * static_cast<double>(s.offset2_ns - 2 * base_offset_ns_) - fit.y_mean;
      sxx += w * dx * dx;
      sxy += w * dx * dy;
    }
    if (sxx > 0.0) {
      fit.slope = sxy / sxx;
      fit.slope_se = 1.0 / std::sqrt(sxx);  // standard error of the slope, weights = 1/sigma^2
    } else {
      fit.slope_se = std::numeric_limits<double>::infinity();
    }
    return fit;
  };

  // Use the drift only once the window pins it down: a line through samples a second apart
  // turns one sample's offset noise (~0.1 ms on a jittery LAN) into a 100 ppm rate error
  // (measured in paper_walk before this rule: 377 ppm after the first poll). Until then the
  // drift is 0 and the offset is the mean of the recent samples only, since older ones carry
  // the drift of their age.
  LineFit fit = fit_line(-std::numeric_limits<double>::infinity());
  double slope = 0.0;
  const bool drift_used = fit.span >= config_.min_drift_span_s * 1e9 &&
                          fit.slope_se <= config_.max_drift_standard_error_ppm * 1e-6;
  if (drift_used) {
    const double max_drift = config_.max_drift_ppm * 1e-6;
    slope = std::clamp(fit.slope, -max_drift, max_drift);
    // A clamped slope is not the samples' own: through the whole window's centroid it would be
    // off by the residual drift times the window's age. Anchor it to the recent samples.
    if (slope != fit.slope) fit = fit_line(-config_.offset_only_window_s * 1e9);
  } else {
    fit = fit_line(-config_.offset_only_window_s * 1e9);
  }
  const double x_mean = fit.x_mean;
  const double y_mean = fit.y_mean;
  const int selected = fit.count;
  drift_ = slope;
  drift_fitted_ = drift_used;
  ref_host_ns_ = ref;
  a_ns_ = y_mean - slope * x_mean;
  if (selected >= config_.min_samples) synchronized_ = true;
}

core::TimeNs ClockSyncEstimator::ToSynced(core::TimeNs host_ns) const {
  if (!has_base_) return host_ns;
  const double dx = static_cast<double>(host_ns - ref_host_ns_);
  return host_ns + base_offset_ns_ + std::llround(a_ns_ + drift_ * dx);
}

core::TimeNs ClockSyncEstimator::ToHost(core::TimeNs synced_ns) const {
  if (!has_base_) return synced_ns;
  // s = h + base + a + b (h - ref)  =>  h = ref + (s - ref - base - a) / (1 + b).
  const double rem = static_cast<double>(synced_ns - ref_host_ns_ - base_offset_ns_) - a_ns_;
  return ref_host_ns_ + std::llround(rem / (1.0 + drift_));
}

}  // namespace trigait::rig
