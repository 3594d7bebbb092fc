#pragma once
// The rig's server: answers NTPv4 clock-sync requests on its port at any time, from any NTP
// client (its clock is the synchronized clock; rig/ntp.h), collects each cycle's measurements, and
// at the cycle's fusion time fuses them (CycleFusion, rig/cycle_fusion.h: every method, per joint)
// through a FusionRunner (rig/fusion_runner.h: on its loop's thread, or on one the application
// gives it); measures the arrival timing of every accepted measurement (the paper's timing metric:
// interval minus design). It keeps neither: each estimate and reception record goes to its
// callback, so a server of any uptime runs in flat memory (the harness streams them to files).
// Touches the world only through the EventLoop (and its clock) and the Transport.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "core/event_loop.h"
#include "core/transport.h"
#include "rig/cycle_fusion.h"
#include "rig/datagram_auth.h"
#include "rig/fusion_runner.h"
#include "rig/rig_geometry.h"
#include "rig/schedule.h"
#include "rig/wire_format.h"

namespace trigait::rig {

/// The arrival of one accepted Measurement datagram.
struct ReceptionRecord {
  std::string sensor;
  /// The datagram's cycle number.
  std::int64_t sequence = 0;
  /// Server clock.
  core::TimeNs receive_time_ns = 0;
  /// The datagram's own stamps (the client's synchronized clock): capture and send.
  core::TimeNs capture_time_ns = 0;
  core::TimeNs send_time_ns = 0;
  /// Since the previous accepted datagram of that sensor, milliseconds (0 for its first).
  double interval_ms = 0.0;
  /// interval_ms minus the designed interval (cycle length x cycle gap); 0 for the first.
  double error_ms = 0.0;
  /// False for a sensor's first datagram (interval and error are then 0, not measured).
  bool has_interval = false;
};

/// The server's configuration. Plain struct, every field defaulted.
struct ServerConfig {
  core::Endpoint listen;
  RigGeometry geometry;
  ScheduleConfig schedule;
  MultiviewModel multiview;
  /// The "filtered" method's tracking filter (fusion/tracking_filter.h).
  fusion::TrackingFilterConfig filter;
  /// What the server says of itself in its NTP answers (rig/ntp.h).
  NtpServerIdentity ntp;
  /// A measurement's capture time must lie within [capture instant - max_capture_age_ms,
  /// capture instant + max_capture_lead_ms] of its cycle (a client takes the newest frame
  /// received by the instant, at most its max_frame_age_ms old; the lead allows for its sync
  /// error); else it is rejected_implausible_time.
  double max_capture_age_ms = 250.0;
  double max_capture_lead_ms = 20.0;
  /// The rig's key (rig/datagram_auth.h): every datagram must be sealed by a known sensor's
  /// key, and a measurement only as the sensor it names; answers are sealed with the server's.
  /// None: plain datagrams.
  std::optional<RigKey> key;
  /// Without a key: NTP answers per source address at most sync_rate_per_s on average, in
  /// bursts of up to sync_burst (a token bucket per source; a flood of requests, spoofed or
  /// not, is not answered beyond it: sync_rate_limited). The rig's clients poll 20/s after a
  /// burst of 100 at 100/s.
  double sync_rate_per_s = 200.0;
  double sync_burst = 200.0;
  /// And over all sources together (a flood from many spoofed addresses): at most this many
  /// answers a second on average, in bursts of as many.
  double sync_total_rate_per_s = 5000.0;

  /// The geometry's problems (rig::CheckGeometry, as field "geometry") and the schedule's
  /// (fields prefixed "schedule.").
  core::ConfigProblems Problems() const;
};

/// The server. Runs on the event loop's thread; loop and transport must outlive it.
class RigServer {
 public:
  /// Throws std::invalid_argument for a configuration with Problems(): an impossible geometry
  /// (fewer than 3 sensors, not on one horizontal plane within 1 mm, collinear, a pair >= 10 m
  /// apart: rig/geometry_check.h), naming the sensors, or an invalid schedule. The cycles are
  /// fused by the runner `make_runner` makes of the fusion (none: InlineFusion, at each
  /// cycle's fusion time on the loop's thread).
  RigServer(ServerConfig config, core::EventLoop& loop, core::Transport& transport,
            const FusionRunnerFactory& make_runner = nullptr);
  ~RigServer();
  RigServer(const RigServer&) = delete;
  RigServer& operator=(const RigServer&) = delete;

  /// Installs the receive handler and arms the fusion timer of the next cycle not yet fused.
  void Start();
  /// Cancels the fusion timer and detaches from the transport, then Flush(). Start() may be
  /// called again: measurements pending for unfused cycles are kept, and no cycle is fused twice.
  void Stop();
  /// Waits for the runner to fuse every cycle handed over and passes their estimates to
  /// on_estimate (InlineFusion: nothing waits). stats() and failure_counts() count every cycle
  /// fused once this returns.
  void Flush();

  const Schedule& schedule() const { return schedule_; }

  struct Stats {
    std::uint64_t received = 0;            ///< Every datagram that arrived.
    std::uint64_t rejected_malformed = 0;  ///< Undecodable, or a message type a server never gets.
    std::uint64_t rejected_unknown_sensor = 0;
    std::uint64_t rejected_duplicate = 0;  ///< Same sensor and cycle again.
    std::uint64_t rejected_stale = 0;      ///< Cycle already fused or older than current - 2.
    std::uint64_t rejected_future = 0;     ///< Cycle more than 2 ahead of the server's.
    /// A capture time outside its cycle's window (ServerConfig::max_capture_age_ms).
    std::uint64_t rejected_implausible_time = 0;
    /// With a key: no valid seal, an unknown sender, or a sensor naming another's index.
    std::uint64_t rejected_unauthenticated = 0;
    /// With a key: a sequence its sender used before (ReplayWindow).
    std::uint64_t rejected_replayed = 0;
    /// NTP requests not answered: over the source's rate (ServerConfig::sync_rate_per_s).
    std::uint64_t sync_rate_limited = 0;
    /// Measurements that never came: per fused cycle, the sensors without one.
    std::uint64_t measurements_missing = 0;
    std::uint64_t fusion_failures = 0;  ///< Readings the math had no answer for.
    std::uint64_t sync_answered = 0;
    std::uint64_t send_failures = 0;
    std::uint64_t measurements_accepted = 0;
    std::uint64_t cycles_fused = 0;
    std::uint64_t trilaterations = 0;
    std::uint64_t estimates = 0;       ///< Estimates handed to on_estimate (every method).
    std::uint64_t swaps_repaired = 0;  ///< Sensors' left/right views exchanged (multiview).
  };
  /// The counts (the fusion's as of the last cycle the runner fused: see Flush()).
  Stats stats() const;
  std::uint64_t rejected_total() const;

  /// Why a method made no estimate for a joint (rig::FailureKey, cycle_fusion.h), counted;
  /// with a runner of another thread, read it after Flush() or Stop() only.
  using FailureKey = rig::FailureKey;
  /// Every reason a failure can be counted under.
  static std::vector<std::string> FailureReasons() { return FusionFailureReasons(); }
  const std::map<FailureKey, std::uint64_t>& failure_counts() const {
    return runner_->fusion().failure_counts();
  }

  /// How often each sensor reported each joint in each tracking state, over the accepted
  /// measurements: (sensor index, joint, state) -> count.
  using StateKey = std::tuple<int, core::JointId, core::TrackingState>;
  const std::map<StateKey, std::uint64_t>& state_counts() const { return state_counts_; }

  /// Called for every estimate, on the loop's thread, in the order made (optional): at the
  /// cycle's fusion time (InlineFusion) or at a later one and at Flush() (another runner).
  std::function<void(const FusedEstimate&)> on_estimate;
  /// Called for every accepted measurement's reception record as it arrives (optional).
  std::function<void(const ReceptionRecord&)> on_reception;
  /// Called with every accepted measurement as it arrives (optional; e.g. the calibration's
  /// collector, rig/calibration.h).
  std::function<void(const MeasurementMessage&)> on_measurement;

 private:
  void OnDatagram(const core::Datagram& datagram);
  // Answers one NTP request from `source` received at `receive_time_ns`; `sealed_for` is
  // the authenticated sender (with a key).
  void AnswerSync(const NtpPacket& request, const core::Endpoint& source,
                  core::TimeNs receive_time_ns);
  // Whether `source` may have another NTP answer now (token bucket).
  bool SyncAllowed(const core::Endpoint& source, core::TimeNs now_ns);
  void OnMeasurement(MeasurementMessage&& message, core::TimeNs receive_time_ns);
  void ArmFusion(std::int64_t cycle);
  void Fuse(std::int64_t cycle);
  // Stop() without the Flush().
  void Detach();
  // The estimates in estimates_ to on_estimate, then cleared.
  void EmitEstimates();

  struct SensorState {
    bool has_previous = false;
    std::int64_t previous_cycle = 0;
    core::TimeNs previous_receive_ns = 0;
  };

  ServerConfig config_;
  core::EventLoop& loop_;
  core::Transport& transport_;
  Schedule schedule_;
  bool running_ = false;
  core::TimerId fusion_timer_ = 0;
  bool has_fused_ = false;
  std::int64_t last_fused_cycle_ = 0;
  // Pending measurements by cycle, then by sensor index (bounded: cycles within +/- 2).
  std::map<std::int64_t, std::map<int, MeasurementMessage>> pending_;
  std::vector<SensorState> sensor_state_;
  Stats stats_;
  std::map<StateKey, std::uint64_t> state_counts_;
  // Where the cycles are fused.
  std::unique_ptr<FusionRunner> runner_;
  // Estimates on their way to on_estimate (kept: its storage is reused).
  std::vector<FusedEstimate> estimates_;
  // With a key: the seals, each sender's replay window, the server's own sequence.
  std::optional<DatagramAuth> auth_;
  std::map<std::uint16_t, ReplayWindow> replay_windows_;
  std::uint64_t next_sequence_ = 0;
  // The sync rate limit: tokens and last refill per source (bounded: the oldest forgotten).
  struct SyncBucket {
    double tokens = 0.0;
    core::TimeNs refilled_ns = 0;
  };
  std::map<core::Endpoint, SyncBucket> sync_buckets_;
  SyncBucket sync_total_bucket_;
};

}  // namespace trigait::rig
