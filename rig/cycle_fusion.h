#pragma once
// The fusion of one cycle's measurements, every method per joint: one "single_<sensor>"
// position from every sensor that tracked the joint (Eq. 8, general form), one
// "trilateration" position when k1, k2 and k3 all tracked it (Eq. 1-4), one "tracker_<sensor>"
// position per sensor from its tracker's 3D joint, one "least_squares" position from the ranges
// of every sensor (fusion/least_squares.h), one "multiview" position fusing the tracker's
// joints (fusion/multiview.h, with the error model MultiviewModel) and one "filtered" (that
// through a causal tracking filter per joint, the state kept from cycle to cycle). The server
// (rig_server.h) has it run at each cycle's fusion time by a FusionRunner (fusion_runner.h: on
// the loop's thread, or rig/os/fusion_thread.h's own). Pure computation: no clock, no I/O.
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "core/config_check.h"
#include "fusion/least_squares.h"
#include "fusion/multiview.h"
#include "fusion/tracking_filter.h"
#include "fusion/trilateration.h"
#include "rig/rig_geometry.h"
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

/// What the fusion counted, over the cycles fused so far.
struct FusionCounts {
  std::uint64_t cycles_fused = 0;
  std::uint64_t fusion_failures = 0;  ///< Readings the math had no answer for.
  std::uint64_t trilaterations = 0;
  std::uint64_t estimates = 0;       ///< Estimates made (every method).
  std::uint64_t swaps_repaired = 0;  ///< Sensors' left/right views exchanged (multiview).
};

/// Why a method made no estimate for a joint in a cycle where some sensor saw it, counted by
/// (method, joint, reason): the fusion error's name ("negative_radicand", ...) or
/// "incomplete" (trilateration: not all of k1, k2, k3 had the joint tracked).
using FailureKey = std::tuple<std::string, core::JointId, std::string>;

/// Every reason a failure can be counted under.
std::vector<std::string> FusionFailureReasons();

class CycleFusion {
 public:
  /// `geometry` must pass CheckGeometry (rig/geometry_check.h) and `multiview` and `filter`
  /// their Problems(): the server validates them; throws std::invalid_argument for a triangle
  /// of k1, k2, k3 with no trilateration frame.
  CycleFusion(const RigGeometry& geometry, const MultiviewModel& multiview,
              const fusion::TrackingFilterConfig& filter);

  /// Fuses `cycle` from its measurements (by sensor index; any subset of the sensors) and
  /// appends its estimates to `estimates`, in a fixed order (joint by joint; then multiview and
  /// filtered per joint). Cycles must come in increasing order (the filters run forward).
  void Fuse(std::int64_t cycle, const std::map<int, MeasurementMessage>& inputs,
            std::vector<FusedEstimate>& estimates);

  const FusionCounts& counts() const { return counts_; }
  const std::map<FailureKey, std::uint64_t>& failure_counts() const { return failure_counts_; }

 private:
  void CountFailure(const std::string& method, core::JointId joint, const std::string& reason);

  RigGeometry geometry_;
  MultiviewModel multiview_;
  fusion::TrackingFilterConfig filter_config_;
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
  // The "filtered" method's state: one tracking filter per joint, fed the multiview fixes.
  std::vector<fusion::TrackingFilter> filters_;
  FusionCounts counts_;
  std::map<FailureKey, std::uint64_t> failure_counts_;

  // Working memory, kept from cycle to cycle so that a cycle allocates nothing once the
  // vectors have grown (this runs 30 times a second for every joint).
  struct TrackedReading {
    int sensor = 0;
    const WireJoint* reading = nullptr;
    core::TimeNs capture_time_ns = 0;
    // Its angles' tangents and cosine (the paper's measurement's and the tracker's point's).
    fusion::Expected<fusion::ReadingAngles> angles = fusion::FusionError::kInvalidReading;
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
  // RangeStart's basis per set of sensors (a bit each), made at the set's first cycle.
  std::unordered_map<std::uint64_t, fusion::RangeStartBasis> range_start_bases_;
};

}  // namespace trigait::rig
