#pragma once
// Client-side clock synchronization: an NTP-style four-timestamp exchange (Yang et al. Eq. 5-7)
// with a filter better than the paper's single exchange (TIMING.md: ntpd/chrony/Huygens):
//   per exchange: offset t = ((T2 - T1) - (T4 - T3)) / 2   (server clock minus client clock),
//                 delay  d = (T2 - T1) + (T4 - T3)         (round trip minus server hold time);
//   |error of t| <= d / 2, and a path asymmetry gives the bias (d_up - d_down) / 2 that no
//   two-way exchange can observe.
// The estimator keeps a window of samples, rejects samples whose delay is far above the window's
// minimum, and fits offset(c) = a + b (c - c_ref) (b = drift, the rate of the server clock
// against the client clock minus 1) by weighted least squares over the client-time midpoints
// (T1 + T4) / 2, weighting a sample by 1 / ((excess delay / 2)^2 + floor^2). It steps once at
// start-up (the first fit) and re-fits on every sample; it restarts (clears the window) only when
// several low-delay samples in a row disagree with the model by more than step_threshold_ms.
#include <cstdint>
#include <deque>

#include "core/config_check.h"
#include "core/time.h"

namespace trigait::rig {

/// How a client synchronizes. Plain configuration, every field defaulted.
struct ClockSyncConfig {
  /// Requests sent at start-up, burst_interval_ms apart.
  int burst_count = 8;
  double burst_interval_ms = 20.0;
  /// One request every poll_interval_s after the burst.
  double poll_interval_s = 1.0;
  /// Samples kept for the fit (ntpd: 8, chrony: up to 64).
  int window_size = 16;
  /// Accepted samples needed before synchronized() is true.
  int min_samples = 4;
  /// A sample is rejected if its delay exceeds the window's lower-quartile delay by more than
  /// max(reject_excess_floor_ms, reject_excess_factor * spread), spread = lower quartile -
  /// minimum (the ordinary jitter, robust to up to 75 % congested samples): queueing spikes and
  /// stalls go, ordinary jitter stays. (A threshold of min + max(0.5 ms, min) rejected half the
  /// samples of a jittery LAN and starved the fit.)
  double reject_excess_factor = 4.0;
  double reject_excess_floor_ms = 0.5;
  /// The weight floor: a sample's offset uncertainty is at least this, microseconds.
  /// Each sample is weighted 1 / (half_excess^2 + floor^2), half_excess = half its delay above
  /// the window minimum; floor = max(weight_floor_us, spread / 2), so on a link whose jitter is
  /// symmetric (where the delay says little of the offset error) the weights stay even.
  double weight_floor_us = 20.0;
  /// The drift is used only when the accepted samples span at least min_drift_span_s of client
  /// time and the fitted slope's standard error is at most max_drift_standard_error_ppm; until
  /// then the drift is taken as 0 and the offset is the weighted mean of the samples of the
  /// last offset_only_window_s. (One sample's offset noise of ~0.1 ms over a 1 s baseline
  /// is a 100 ppm rate error: measured in paper_walk, 377 ppm after the first poll.)
  double min_drift_span_s = 1.0;
  double max_drift_standard_error_ppm = 25.0;
  double offset_only_window_s = 0.5;
  /// The fitted drift is clamped to +/- this: beyond any two clocks the loader accepts (each
  /// within +/-1000 ppm, so 2000 ppm apart). (ntpd's 500 ppm is a limit on slewing a kernel
  /// clock; this estimator slews nothing, and a clamp below the true drift leaves the residual
  /// drift times the window's age as offset error: 3.4 ms p99 at 1000 ppm, measured.) When it
  /// clamps, the offset is anchored to the samples of the last offset_only_window_s.
  double max_drift_ppm = 2500.0;
  /// A persistent error of more than max(this, 6 x the window's delay spread) over
  /// step_after_samples low-delay samples in a row restarts the estimator (the server clock
  /// stepped, or the client's did). (At 5 ms a 4 ms step was fitted as drift for ~15 s.)
  /// Until the drift is fitted, max_drift_ppm times a sample's distance from the model's
  /// reference is allowed on top (an untracked drift is no step).
  double step_threshold_ms = 1.0;
  int step_after_samples = 3;

  /// Every field in its range; window_size and burst_count at least min_samples (a burst of
  /// fewer answers cannot synchronize a client, which would then wait for poll_interval_s
  /// polls: 4 s with burst_count 2); step_after_samples at most window_size.
  core::ConfigProblems Problems() const;
};

/// Estimates the server clock from a client's host clock. Sans-IO: fed with timestamps only.
/// Not thread-safe (one event-loop thread).
class ClockSyncEstimator {
 public:
  /// Throws std::invalid_argument for a configuration with Problems().
  explicit ClockSyncEstimator(ClockSyncConfig config = {});

  /// Adds one exchange: t1 client send, t2 server receive, t3 server send (server clock), t4
  /// client receive (client clock), all nanoseconds. Returns true if the sample was accepted
  /// into the fit; false if it is impossible (t4 < t1, t3 < t2, negative delay) or its delay is
  /// far above the window minimum.
  bool AddSample(core::TimeNs t1, core::TimeNs t2, core::TimeNs t3, core::TimeNs t4);

  /// True once min_samples samples have been accepted (since the last restart).
  bool synchronized() const { return synchronized_; }
  /// A low-delay sample disagreed with the model by more than the step threshold, and no
  /// agreeing one has come since: the clocks may have stepped (a restart follows after
  /// step_after_samples in a row). A client sends nothing meanwhile.
  bool step_suspected() const { return consecutive_far_ > 0; }
  /// Forgets every sample: unsynchronized until min_samples new ones (a client whose own clock
  /// was stepped: the old samples describe a clock that is gone). Counts as a restart.
  void Reset();
  /// The server time at client host time `host_ns`, from the current fit (before
  /// synchronization: the fit of the samples so far; host_ns itself if there is none).
  core::TimeNs ToSynced(core::TimeNs host_ns) const;
  /// The client host time at server time `synced_ns` (inverse of ToSynced).
  core::TimeNs ToHost(core::TimeNs synced_ns) const;

  /// Delay d of the last sample (accepted or not), milliseconds; 0 before any.
  double last_delay_ms() const { return core::NsToMs(last_delay_ns_); }
  /// Offset t of the last sample, nanoseconds.
  core::TimeNs last_offset_ns() const { return last_offset_ns_; }
  /// The smallest delay in the window, milliseconds.
  double min_delay_ms() const;
  /// The fitted drift, parts per million (server rate over client rate minus 1).
  double drift_ppm() const { return drift_ * 1e6; }
  /// The fitted offset at client time `host_ns`, nanoseconds (ToSynced(host_ns) - host_ns).
  core::TimeNs OffsetAt(core::TimeNs host_ns) const { return ToSynced(host_ns) - host_ns; }

  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t rejected() const { return rejected_; }
  std::uint64_t restarts() const { return restarts_; }
  std::size_t window_samples() const { return window_.size(); }

 private:
  struct Sample {
    core::TimeNs mid_host_ns = 0;  // (t1 + t4) / 2, client clock
    core::TimeNs offset2_ns = 0;   // twice the offset: (t2 - t1) - (t4 - t3), exact
    core::TimeNs delay_ns = 0;
    bool far = false;  // disagreed with the model by more than step_threshold_ms on arrival
  };
  void Fit();
  /// The delay statistics the filter and the weights use, over the window (plus `extra_ns`
  /// when >= 0): minimum, rejection threshold and weight floor, nanoseconds.
  struct DelayFilter {
    double min_ns = 0.0;
    double spread_ns = 0.0;  ///< lower quartile minus minimum: the ordinary jitter
    double threshold_ns = 0.0;
    double weight_floor_ns = 0.0;
  };
  DelayFilter MakeDelayFilter(core::TimeNs extra_ns) const;
  void Restart();

  ClockSyncConfig config_;
  std::deque<Sample> window_;
  // Model: offset(h) = base_offset_ns_ + a_ns_ + drift_ * (h - ref_host_ns_).
  bool has_base_ = false;
  core::TimeNs base_offset_ns_ = 0;
  core::TimeNs ref_host_ns_ = 0;
  double a_ns_ = 0.0;
  double drift_ = 0.0;
  bool drift_fitted_ = false;  // the fit uses a drift (else offset only)
  bool synchronized_ = false;
  int consecutive_far_ = 0;
  core::TimeNs last_delay_ns_ = 0;
  core::TimeNs last_offset_ns_ = 0;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t restarts_ = 0;
};

}  // namespace trigait::rig
