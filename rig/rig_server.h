#pragma once
// The rig's server: answers clock-sync requests at any time (its clock is the synchronized
// clock), collects each cycle's measurements, and at the cycle's fusion time computes, per joint,
// one "single_<sensor>" position from every sensor that tracked it (Eq. 8, general form), one
// "trilateration" position when k1, k2 and k3 all tracked it (Eq. 1-4), one "tracker_<sensor>"
// position per sensor from its tracker's 3D joint, one "least_squares" position from the
// ranges of every sensor (fusion/least_squares.h), and one "multiview" position fusing those
// (fusion/multiview.h, with the error model MultiviewModel), and measures the arrival
// timing of every accepted measurement (the paper's timing metric: interval minus design). It
// keeps neither: each estimate and reception record goes to its callback as it is made, so a
// server of any uptime runs in flat memory (the harness streams them to files).
// Touches the world only through the EventLoop (and its clock) and the Transport.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "core/event_loop.h"
#include "core/transport.h"
#include "fusion/least_squares.h"
#include "fusion/multiview.h"
#include "fusion/tracking_filter.h"
#include "fusion/trilateration.h"
#include "rig/rig_geometry.h"
#include "rig/schedule.h"
#include "rig/wire_format.h"

namespace trigait::rig {

/// One fused (or single-sensor) position.
struct FusedEstimate {
  std::int64_t cycle = 0;
  core::JointId joint = core::JointId::kHipLeft;
  /// "trilateration", "single_<sensor name>" (Eq. 8 from the paper's measurement),
  /// "tracker_<sensor name>" (that sensor's tracker joint alone), "least_squares" (range-only
  /// from the paper's measurement, any N >= 3), "multiview" (every sensor's tracker joint
  /// fused) or "filtered" (multiview through a causal per-joint tracking filter).
  std::string method;
  /// Server clock: the mean capture time of the inputs (a single's own capture time).
  core::TimeNs time_ns = 0;
  core::Vec3 p_W_m;
};

/// The arrival of one accepted Measurement datagram.
struct ReceptionRecord {
  std::string sensor;
  /// The datagram's cycle number.
  std::uint64_t sequence = 0;
  /// Server clock.
  core::TimeNs receive_time_ns = 0;
  /// Since the previous accepted datagram of that sensor, milliseconds (0 for its first).
  double interval_ms = 0.0;
  /// interval_ms minus the designed interval (cycle length x cycle gap); 0 for the first.
  double error_ms = 0.0;
  /// False for a sensor's first datagram (interval and error are then 0, not measured).
  bool has_interval = false;
};

/// The error model of the tracker's 3D joints for multi-view fusion (fusion/multiview.h): the
/// sd across a sensor's viewing ray and along it grow with the joint's range; Inferred joints'
/// are larger by a factor.
struct MultiviewModel {
  double across_mm_per_m = 10.0;  ///< sd across the ray per metre of range
  double along_mm_per_m = 20.0;   ///< sd along the ray per metre of range
  double inferred_factor = 3.0;   ///< both sds x this for an Inferred joint
  /// Both sds x border_factor for a joint whose pixel is within border_px of the image's edge
  /// (a body the image cuts is tracked worse by the SDK) [E].
  double border_px = 20.0;
  double border_factor = 2.0;
  double gate_z = 3.09;  ///< the consistency gate (fusion::MultiviewConfig)
  int min_views = 2;     ///< fewer views: no multiview estimate
  /// Time alignment: each view is moved to the views' mean capture time along the joint's
  /// tracked velocity (the "filtered" method's filter, as it stood before this cycle) before
  /// the views are fused, so frames up to 33 ms apart are not fused as if simultaneous. Off, or
  /// with no track younger than the filter's max_gap_s, the views are fused as taken.
  bool time_align = true;
  /// Left/right swap repair: a sensor whose left and right views of a pair of joints make both
  /// joints fail the consistency gate, and pass it exchanged (with a chi2 lower by the 3-dof
  /// 0.999 quantile), has them exchanged before the fusion (needs another sensor with each).
  bool swap_repair = true;

  /// Sds of 0.01-1000 mm/m, factors of 1-100, a border of 0-1000 px, a gate of 0-100, 1-32
  /// views.
  core::ConfigProblems Problems() const;
};

/// A tracking filter's configuration problems: sds of 0.001-1000, a gate of 0.1-1000, 1-1000
/// rejections, a gap of 0.001-60 s.
core::ConfigProblems FilterProblems(const fusion::TrackingFilterConfig& filter);

/// The server's configuration. Plain struct, every field defaulted.
struct ServerConfig {
  core::Endpoint listen;
  RigGeometry geometry;
  ScheduleConfig schedule;
  MultiviewModel multiview;
  /// The "filtered" method's tracking filter (fusion/tracking_filter.h).
  fusion::TrackingFilterConfig filter;

  /// The geometry's problems (rig::CheckGeometry, as field "geometry") and the schedule's
  /// (fields prefixed "schedule.").
  core::ConfigProblems Problems() const;
};

/// The server. Runs on the event loop's thread; loop and transport must outlive it.
class RigServer {
 public:
  /// Throws std::invalid_argument for a configuration with Problems(): an impossible geometry
  /// (fewer than 3 sensors, not on one horizontal plane within 1 mm, collinear, a pair >= 10 m
  /// apart: rig/geometry_check.h), naming the sensors, or an invalid schedule.
  RigServer(ServerConfig config, core::EventLoop& loop, core::Transport& transport);
  ~RigServer();
  RigServer(const RigServer&) = delete;
  RigServer& operator=(const RigServer&) = delete;

  /// Installs the receive handler and arms the fusion timer of the next cycle not yet fused.
  void Start();
  /// Cancels the fusion timer and detaches from the transport. Start() may be called again:
  /// measurements pending for unfused cycles are kept, and no cycle is fused twice.
  void Stop();

  const Schedule& schedule() const { return schedule_; }

  struct Stats {
    std::uint64_t received = 0;            ///< Every datagram that arrived.
    std::uint64_t rejected_malformed = 0;  ///< Undecodable, or a message type a server never gets.
    std::uint64_t rejected_unknown_sensor = 0;
    std::uint64_t rejected_duplicate = 0;  ///< Same sensor and cycle again.
    std::uint64_t rejected_stale = 0;      ///< Cycle already fused or older than current - 2.
    std::uint64_t rejected_future = 0;     ///< Cycle more than 2 ahead of the server's.
    std::uint64_t fusion_failures = 0;     ///< Readings the math had no answer for.
    std::uint64_t sync_answered = 0;
    std::uint64_t send_failures = 0;
    std::uint64_t measurements_accepted = 0;
    std::uint64_t cycles_fused = 0;
    std::uint64_t trilaterations = 0;
    std::uint64_t estimates = 0;       ///< Estimates handed to on_estimate (every method).
    std::uint64_t swaps_repaired = 0;  ///< Sensors' left/right views exchanged (multiview).
  };
  Stats stats() const { return stats_; }
  std::uint64_t rejected_total() const;

  /// Why a method made no estimate for a joint in a cycle where some sensor saw it, counted by
  /// (method, joint, reason): the fusion error's name ("negative_radicand", ...) or
  /// "incomplete" (trilateration: not all of k1, k2, k3 had the joint tracked).
  using FailureKey = std::tuple<std::string, core::JointId, std::string>;
  /// Every reason a failure can be counted under.
  static std::vector<std::string> FailureReasons();
  const std::map<FailureKey, std::uint64_t>& failure_counts() const { return failure_counts_; }

  /// How often each sensor reported each joint in each tracking state, over the accepted
  /// measurements: (sensor index, joint, state) -> count.
  using StateKey = std::tuple<int, core::JointId, core::TrackingState>;
  const std::map<StateKey, std::uint64_t>& state_counts() const { return state_counts_; }

  /// Called for every estimate as it is produced, on the loop's thread (optional).
  std::function<void(const FusedEstimate&)> on_estimate;
  /// Called for every accepted measurement's reception record as it arrives (optional).
  std::function<void(const ReceptionRecord&)> on_reception;
  /// Called with every accepted measurement as it arrives (optional; e.g. the calibration's
  /// collector, rig/calibration.h).
  std::function<void(const MeasurementMessage&)> on_measurement;

 private:
  void OnDatagram(const core::Datagram& datagram);
  void OnMeasurement(const MeasurementMessage& message, core::TimeNs receive_time_ns);
  void ArmFusion(std::int64_t cycle);
  void Fuse(std::int64_t cycle);
  void CountFailure(const std::string& method, core::JointId joint, const std::string& reason);
  void Emit(FusedEstimate estimate);

  struct SensorState {
    bool has_previous = false;
    std::int64_t previous_cycle = 0;
    core::TimeNs previous_receive_ns = 0;
  };

  ServerConfig config_;
  core::EventLoop& loop_;
  core::Transport& transport_;
  Schedule schedule_;
  fusion::TrilaterationFrame frame_;
  PlaneFrame plane_;
  fusion::PlaneSide side_ = fusion::PlaneSide::kNegativeZ;
  // Per sensor, what every cycle's fusion needs of its pose and name, made once.
  struct SensorConstants {
    Eigen::Matrix3d R_WC;
    Eigen::Vector3d p_WC;
    std::string single_method;   // "single_<name>"
    std::string tracker_method;  // "tracker_<name>"
  };
  std::vector<SensorConstants> sensor_constants_;
  bool running_ = false;
  core::TimerId fusion_timer_ = 0;
  bool has_fused_ = false;
  std::int64_t last_fused_cycle_ = 0;
  // Pending measurements by cycle, then by sensor index (bounded: cycles within +/- 2).
  std::map<std::int64_t, std::map<int, MeasurementMessage>> pending_;
  std::vector<SensorState> sensor_state_;
  Stats stats_;
  std::map<FailureKey, std::uint64_t> failure_counts_;
  std::map<StateKey, std::uint64_t> state_counts_;
  // The "filtered" method's state: one tracking filter per joint, fed the multiview fixes.
  std::vector<fusion::TrackingFilter> filters_;

  // Fuse's working memory, kept from cycle to cycle so that a cycle allocates nothing once the
  // vectors have grown (this runs 30 times a second for every joint).
  struct TrackedReading {
    int sensor = 0;
    const WireJoint* reading = nullptr;
    core::TimeNs capture_time_ns = 0;
    // Eq. 2 of the paper's measurement (the trilateration's and the least squares' range).
    fusion::Expected<double> range_m = fusion::FusionError::kInvalidReading;
  };
  struct JointViews {
    std::vector<fusion::View> views;
    std::vector<core::TimeNs> times;
    std::vector<int> sensors;
    bool seen = false;
  };
  std::vector<TrackedReading> tracked_scratch_;
  std::array<JointViews, core::kJointCount> joint_views_scratch_;
  std::vector<fusion::RangeObservation> ranges_scratch_;
  std::vector<core::TimeNs> times_scratch_;
  std::vector<Eigen::Vector3d> points_scratch_;
  std::vector<std::size_t> order_scratch_;
};

}  // namespace trigait::rig
