#pragma once
// One Kinect PC of the rig: synchronizes its clock to the server's, then in every cycle's send
// slot measures the newest frame captured by the cycle's capture instant and sends it.
// Touches the world only through the EventLoop (and its clock), the Transport and the
// SensorDriver it is given; all protocol decisions are in plain functions of packets and times.
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>

#include "core/event_loop.h"
#include "core/sensor_driver.h"
#include "core/transport.h"
#include "rig/clock_sync.h"
#include "rig/datagram_auth.h"
#include "rig/measurement.h"
#include "rig/schedule.h"
#include "rig/wire_format.h"

namespace trigait::rig {

/// A client's configuration. Plain struct, every field defaulted.
struct ClientConfig {
  /// The sensor's name ("k1"), for logs.
  std::string sensor_name;
  /// The sensor's position in the rig's order (0 = k1); also its send slot.
  int sensor_index = 0;
  /// How many clients share the schedule.
  int client_count = 3;
  /// Where the server listens.
  core::Endpoint server;
  /// The NTP server the clock syncs to (rig/ntp.h); an empty host: the rig's server, which
  /// answers NTP on its port. Any NTPv4 server will do (chronyd, ntpd, ...).
  core::Endpoint sync_server;
  ScheduleConfig schedule;
  ClockSyncConfig sync;
  MeasurementConfig measurement;
  /// A frame received more than this before the capture instant counts as missing.
  double max_frame_age_ms = 100.0;
  /// Known latency from exposure to host reception, subtracted from the receive time to give
  /// the reported capture time (0: report the host receive time).
  double frame_latency_ms = 0.0;
  /// Sync requests kept waiting for their answer (older ones are forgotten).
  int max_outstanding_sync = 32;
  /// The rig's key (rig/datagram_auth.h): measurements and the requests to the rig's server
  /// are sealed with this sensor's key, and only answers sealed by the server are used. (A
  /// separate sync_server is plain NTP.) None: plain datagrams.
  std::optional<RigKey> key;

  /// Every field in its range, and the schedule's, sync's and measurement's Problems() (their
  /// fields prefixed "schedule.", "sync.", "measurement.").
  core::ConfigProblems Problems() const;
};

/// One Kinect client. Runs on the event loop's thread; the loop, transport and driver must
/// outlive it (or Stop() must be called first).
class RigClient {
 public:
  /// Throws std::invalid_argument for a configuration with Problems() or a driver whose
  /// intrinsics have Problems().
  RigClient(ClientConfig config, core::EventLoop& loop, core::Transport& transport,
            core::SensorDriver& driver);
  ~RigClient();
  RigClient(const RigClient&) = delete;
  RigClient& operator=(const RigClient&) = delete;

  /// Installs the receive handler, sends the sync burst, then polls every poll_interval_s; once
  /// synchronized, sends one Measurement per cycle in its slot.
  void Start();
  /// Cancels all timers and detaches from the transport. Start() may be called again.
  void Stop();

  bool synchronized() const { return sync_.synchronized(); }
  /// The client's estimate of the server's time now, nanoseconds.
  core::TimeNs SyncedNowNs() const { return sync_.ToSynced(loop_.clock().NowNs()); }
  const ClockSyncEstimator& sync() const { return sync_; }
  const Schedule& schedule() const { return schedule_; }

  struct Stats {
    std::uint64_t sent = 0;            ///< Measurement datagrams handed to the transport.
    std::uint64_t frames_missing = 0;  ///< Cycles without a (fresh enough) frame.
    std::uint64_t sync_requests = 0;
    std::uint64_t sync_responses = 0;  ///< Responses matched to a request and fed to the filter.
    std::uint64_t rejected = 0;        ///< Datagrams dropped: malformed, unexpected, unmatched.
    /// With a key: answers without the server's valid seal, or replayed.
    std::uint64_t rejected_unauthenticated = 0;
    std::uint64_t rejected_replayed = 0;
    std::uint64_t sync_samples_rejected = 0;  ///< Matched responses the delay filter rejected.
    /// NTP answers of a server without time (leap 3, stratum 16+), and kisses of death
    /// (stratum 0: RATE doubles the poll interval, DENY and RSTR stop the sync).
    std::uint64_t sync_unsynchronized = 0;
    std::uint64_t sync_kisses = 0;
    std::uint64_t send_failures = 0;  ///< SendTo returned false.
    std::uint64_t late_skipped = 0;   ///< Slots missed because the timer fired past the fusion.
    /// Slots whose newest frame had been sent already (a cycle shorter than the frame period,
    /// e.g. fusion.rate frame with a device clock slower than the synchronized clock).
    std::uint64_t frames_repeated = 0;
    /// Times its own clock was set (core::Clock::step_count): each restarts the sync from
    /// scratch, and nothing is sent until it is synchronized again.
    std::uint64_t clock_steps = 0;
    /// Slots in which nothing was sent because the clock was out of sync: the sync restarted,
    /// or a step is suspected (ClockSyncEstimator::step_suspected).
    std::uint64_t sends_withheld = 0;
    /// From Start() to the first usable sync (synchronized), on this client's clock, ms; -1
    /// before it.
    double time_to_sync_ms = -1.0;
  };
  Stats stats() const { return stats_; }

 private:
  void SendSyncRequest();
  // Sends `bytes` to `to`, sealed when the datagram is for the rig's server and there is a key.
  bool Send(const core::Endpoint& to, std::span<const std::uint8_t> bytes);
  // Whether the host clock was set since last seen; if so, starts the sync over (a burst now).
  bool HandleClockStep();
  // A burst of `count` requests from now on (unless one is under way).
  void StartBurst(int count);
  void OnDatagram(const core::Datagram& datagram);
  void ScheduleNextSend();
  void OnSendSlot(std::int64_t cycle);

  ClientConfig config_;
  core::EventLoop& loop_;
  core::Transport& transport_;
  core::SensorDriver& driver_;
  Schedule schedule_;
  ClockSyncEstimator sync_;
  bool running_ = false;
  // Requests waiting for their answer: the transmit timestamp as sent and its exact time.
  struct Outstanding {
    std::uint64_t transmit_timestamp = 0;
    core::TimeNs t1_ns = 0;
  };
  std::deque<Outstanding> outstanding_;
  core::Endpoint sync_server_;       // config_.sync_server, or the server
  double poll_interval_s_ = 0;       // grows on a RATE kiss
  bool sync_denied_ = false;         // a DENY or RSTR kiss: no more requests
  std::uint64_t restarts_seen_ = 0;  // the estimator restarts answered with a new burst
  std::uint64_t clock_steps_seen_ = 0;
  core::TimeNs start_ns_ = 0;  // when Start() ran (this client's clock)
  core::TimerId sync_timer_ = 0;
  core::TimerId send_timer_ = 0;
  std::int64_t next_cycle_ = 0;  // the cycle send_timer_ is for
  bool has_last_cycle_ = false;
  std::int64_t last_cycle_ = 0;  // the last cycle whose slot was handled
  bool has_sent_frame_ = false;
  std::uint64_t last_sent_frame_sequence_ = 0;  // the newest frame sent
  int burst_remaining_ = 0;
  Stats stats_;
  // With a key: the seals, the server's replay window, this client's sequence.
  std::optional<DatagramAuth> auth_;
  ReplayWindow server_window_;
  std::uint64_t next_sequence_ = 0;
};

}  // namespace trigait::rig
