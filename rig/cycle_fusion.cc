#include "rig/cycle_fusion.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

namespace trigait::rig {
namespace {

// The trilateration's reason when not all three sensors had the joint tracked.
constexpr const char* kIncompleteReason = "incomplete";

// The methods' names (those of single sensors are made per sensor: SensorConstants).
const std::string kTrilateration = "trilateration";
const std::string kLeastSquares = "least_squares";
const std::string kMultiview = "multiview";
const std::string kFiltered = "filtered";

// The reason a fusion result is no estimate: its error, or a value that is not finite.
template <class T>
std::string FailureName(const fusion::Expected<T>& result) {
  return std::string(
      fusion::FusionErrorName(result ? fusion::FusionError::kNonFiniteResult : result.error()));
}

// The trilateration frame from the calibrated positions (Eq. 1), or a configuration error.
fusion::TrilaterationFrame MakeFrame(const RigGeometry& geometry) {
  const auto frame =
      fusion::MakeTrilaterationFrame(SensorDistance(geometry, 0, 1), SensorDistance(geometry, 0, 2),
                                     SensorDistance(geometry, 1, 2));
  if (!frame) {
    throw std::invalid_argument(
        "rig server: the triangle of " + geometry.sensors[0].name + ", " +
        geometry.sensors[1].name + ", " + geometry.sensors[2].name +
        " has no trilateration frame: " + std::string(fusion::FusionErrorName(frame.error())));
  }
  return frame.value();
}

// Mean of int64 times without overflow: the first plus the mean of the differences.
core::TimeNs MeanTime(std::span<const core::TimeNs> times) {
  if (times.empty()) return 0;
  // Exact in integers about the first time; times so far apart that a difference or the sum
  // overflows (the server rejects such capture times: it never happens) average in double.
  core::TimeNs sum = 0;
  bool overflow = false;
  for (const core::TimeNs t : times) {
    core::TimeNs difference = 0;
    overflow = overflow || __builtin_sub_overflow(t, times.front(), &difference) ||
               __builtin_add_overflow(sum, difference, &sum);
  }
  if (!overflow) return times.front() + sum / static_cast<core::TimeNs>(times.size());
  double mean = 0.0;
  for (const core::TimeNs t : times)
    mean += static_cast<double>(t) / static_cast<double>(times.size());
  return static_cast<core::TimeNs>(std::clamp(mean, -9.2e18, 9.2e18));
}

// Whether `views` fused without gating pass the consistency gate at gate_z (fewer than two
// views: no test, they pass); `chi2` receives their chi2 (0 then).
bool Consistent(const std::vector<fusion::View>& views, double gate_z, double& chi2) {
  chi2 = 0.0;
  if (views.size() < 2) return true;
  fusion::MultiviewConfig ungated;
  ungated.gate_z = 100.0;
  ungated.min_views = 1;
  const auto fix = fusion::FuseViews(views, ungated);
  if (!fix) return false;
  chi2 = fix.value().chi2;
  return chi2 <= fusion::ChiSquareGate(fix.value().dof, gate_z);
}

// Left/right swap repair for one pair of joints: a sensor that has both views, while at least
// one other sensor has each, gets its two views exchanged when, as labelled, neither joint's
// views pass the consistency gate (fusion/multiview.h) and, exchanged, both do, with a chi2
// lower by more than the 3-dof 0.999 quantile (16.27): the swap explains its disagreement with
// the others, and nothing less would. Sensors are tried in order, each against the views as
// already repaired. Returns the number of sensors exchanged.
int RepairSwaps(std::vector<fusion::View>& left, std::vector<core::TimeNs>& left_times,
                const std::vector<int>& left_sensors, std::vector<fusion::View>& right,
                std::vector<core::TimeNs>& right_times, const std::vector<int>& right_sensors,
                double gate_z) {
  constexpr double kSwapGainChi2 = 16.27;
  if (left.size() < 2 || right.size() < 2) return 0;
  int repaired = 0;
  // The views as labelled (or as repaired so far): checked once, again after each exchange.
  double left_chi2 = 0.0, right_chi2 = 0.0;
  // Either consistent as labelled: nothing to repair (the right is not checked when the left is).
  bool labelled_left_ok = Consistent(left, gate_z, left_chi2);
  if (labelled_left_ok) return 0;
  bool labelled_right_ok = Consistent(right, gate_z, right_chi2);
  for (std::size_t i = 0; i < left.size(); ++i) {
    if (labelled_left_ok || labelled_right_ok) break;  // nothing later can change that
    const auto at = std::find(right_sensors.begin(), right_sensors.end(), left_sensors[i]);
    if (at == right_sensors.end()) continue;
    const auto j = static_cast<std::size_t>(at - right_sensors.begin());
    std::swap(left[i], right[j]);
    double swapped_left_chi2 = 0.0, swapped_right_chi2 = 0.0;
    const bool swapped_ok = Consistent(left, gate_z, swapped_left_chi2) &&
                            Consistent(right, gate_z, swapped_right_chi2);
    if (swapped_ok &&
        swapped_left_chi2 + swapped_right_chi2 < left_chi2 + right_chi2 - kSwapGainChi2) {
      std::swap(left_times[i], right_times[j]);
      ++repaired;
      // Both consistent now (swapped_ok): no further sensor is tried.
      labelled_left_ok = labelled_right_ok = true;
      left_chi2 = swapped_left_chi2;
      right_chi2 = swapped_right_chi2;
    } else {
      std::swap(left[i], right[j]);  // back as labelled
    }
  }
  return repaired;
}

}  // namespace

core::ConfigProblems MultiviewModel::Problems() const {
  core::ConfigCheck check;
  check.Range("across_mm_per_m", across_mm_per_m, 0.01, 1000.0)
      .Range("along_mm_per_m", along_mm_per_m, 0.01, 1000.0)
      .Range("inferred_factor", inferred_factor, 1.0, 100.0)
      .Range("border_px", border_px, 0.0, 1000.0)
      .Range("border_factor", border_factor, 1.0, 100.0)
      .Range("gate_z", gate_z, 0.0, 100.0)
      .IntRange("min_views", min_views, 1, 32);
  return check.problems();
}

core::ConfigProblems FilterProblems(const fusion::TrackingFilterConfig& filter) {
  core::ConfigCheck check;
  check.Range("acceleration_sd_m_s2", filter.acceleration_sd_m_s2, 0.001, 1000.0)
      .Range("gate_chi2", filter.gate_chi2, 0.1, 1000.0)
      .IntRange("max_rejections", filter.max_rejections, 1, 1000)
      .Range("max_gap_s", filter.max_gap_s, 0.001, 60.0)
      .Range("initial_velocity_sd_m_s", filter.initial_velocity_sd_m_s, 0.001, 1000.0);
  return check.problems();
}

std::vector<std::string> FusionFailureReasons() {
  std::vector<std::string> reasons = {kIncompleteReason};
  for (const fusion::FusionError error : fusion::kAllFusionErrors)
    reasons.emplace_back(fusion::FusionErrorName(error));
  return reasons;
}

CycleFusion::CycleFusion(const RigGeometry& geometry, const MultiviewModel& multiview,
                         const fusion::TrackingFilterConfig& filter)
    : geometry_(geometry),
      multiview_(multiview),
      filter_config_(filter),
      frame_(MakeFrame(geometry_)),
      plane_(MakePlaneFrame(geometry_)),
      side_(PointsOnPositiveZ(geometry_, plane_) ? fusion::PlaneSide::kPositiveZ
                                                 : fusion::PlaneSide::kNegativeZ),
      filters_(static_cast<std::size_t>(core::kJointCount), fusion::TrackingFilter(filter)) {
  for (const core::SensorPlacement& placement : geometry_.sensors) {
    sensor_constants_.push_back(
        {CameraRotationMatrix(placement),
         Eigen::Vector3d(placement.p_WC_m.x, placement.p_WC_m.y, placement.p_WC_m.z),
         "single_" + placement.name, "tracker_" + placement.name});
  }
}

void CycleFusion::Fuse(std::int64_t cycle, const std::map<int, MeasurementMessage>& inputs,
                       std::vector<FusedEstimate>& estimates) {
  ++counts_.cycles_fused;
  // An estimate made: counted and appended.
  // An estimate made: counted and made in place (its method name copied once: this runs for
  // every estimate).
  auto emit = [&](core::JointId joint, const std::string& method, core::TimeNs time_ns,
                  const Eigen::Vector3d& p_W_m) {
    ++counts_.estimates;
    estimates.emplace_back(cycle, joint, method, time_ns,
                           core::Vec3{p_W_m.x(), p_W_m.y(), p_W_m.z()});
  };

  // Each joint's views for multiview (the tracker's joints), their capture times and sensors.
  for (JointViews& joint : joint_views_scratch_) {
    joint.views.clear();
    joint.times.clear();
    joint.sensors.clear();
    joint.seen = false;
  }
  for (int joint_index = 0; joint_index < core::kJointCount; ++joint_index) {
    const auto joint = static_cast<core::JointId>(joint_index);
    JointViews& joint_views = joint_views_scratch_[static_cast<std::size_t>(joint_index)];
    // Each sensor's tracked reading of this joint, in sensor order (the wire guarantees at most
    // one per joint), with its angles' trigonometry and its range (Eq. 2) worked out once for
    // the methods that need them.
    std::vector<TrackedReading>& tracked = tracked_scratch_;
    tracked.clear();
    for (const auto& [sensor, message] : inputs) {
      for (const WireJoint& w : message.joints) {
        if (w.joint == joint && w.state != core::TrackingState::kNotTracked) {
          const auto angles = fusion::AnglesOf(w.theta1_rad, w.theta2_rad);
          tracked.push_back({sensor, &w, message.capture_time_ns, angles,
                             fusion::RangeFromAngles(w.depth_m, angles)});
          break;
        }
      }
    }
    if (tracked.empty()) continue;
    joint_views.seen = true;

    // Trilateration (Eq. 1-4) when k1, k2 and k3 all have it, mapped from T back to W; a
    // reading without a range fails it with that reading's error (as fusion::Trilaterate).
    if (tracked.size() >= 3 && tracked[0].sensor == 0 && tracked[1].sensor == 1 &&
        tracked[2].sensor == 2) {
      const auto p_T = [&]() -> fusion::Expected<Eigen::Vector3d> {
        for (std::size_t i = 0; i < 3; ++i) {
          if (!tracked[i].range_m) return tracked[i].range_m.error();
        }
        return fusion::TrilaterateRanges(
            frame_,
            {tracked[0].range_m.value(), tracked[1].range_m.value(), tracked[2].range_m.value()},
            side_);
      }();
      if (p_T && p_T.value().allFinite()) {
        const core::Vec3 p_W = plane_.ToWorld({p_T.value().x(), p_T.value().y(), p_T.value().z()});
        ++counts_.trilaterations;
        emit(joint, kTrilateration,
             MeanTime(std::array<core::TimeNs, 3>{tracked[0].capture_time_ns,
                                                  tracked[1].capture_time_ns,
                                                  tracked[2].capture_time_ns}),
             Eigen::Vector3d(p_W.x, p_W.y, p_W.z));
      } else {
        ++counts_.fusion_failures;
        CountFailure("trilateration", joint, FailureName(p_T));
      }
    } else {
      CountFailure("trilateration", joint, kIncompleteReason);
    }

    // Single-sensor positions (Eq. 8, general form) with each camera's calibrated pose, from
    // the paper's measurement and from the tracker's own joint; the latter are the views of
    // the multi-view fusion.
    for (const TrackedReading& entry : tracked) {
      const int sensor = entry.sensor;
      const core::SensorPlacement& placement = geometry_.sensors[static_cast<std::size_t>(sensor)];
      const SensorConstants& constants = sensor_constants_[static_cast<std::size_t>(sensor)];
      const Eigen::Matrix3d& R_WC = constants.R_WC;
      const Eigen::Vector3d& p_WC = constants.p_WC;
      // The point at `depth_m` along the reading's angles, in C (PointInCameraFrame) and in W
      // (an estimate of `method`).
      auto emit_single = [&](const std::string& method, double depth_m) {
        const auto camera_point = fusion::PointFromAngles(depth_m, entry.angles);
        const auto p_W =
            camera_point ? fusion::CameraToWorld(camera_point.value(), R_WC, p_WC) : camera_point;
        if (!p_W || !p_W.value().allFinite()) {
          ++counts_.fusion_failures;
          CountFailure(method, joint, FailureName(p_W));
          return fusion::Expected<Eigen::Vector3d>(fusion::FusionError::kNonFiniteResult);
        }
        emit(joint, method, entry.capture_time_ns, p_W.value());
        return p_W;
      };
      const WireJoint& w = *entry.reading;
      static_cast<void>(emit_single(constants.single_method, w.depth_m));
      if (!(w.tracker_depth_m > 0.0)) continue;
      const auto tracker_point = emit_single(constants.tracker_method, w.tracker_depth_m);
      if (!tracker_point) continue;
      // The view's error model: sds growing with range, larger for an Inferred joint.
      const MultiviewModel& model = multiview_;
      const double range_m = (tracker_point.value() - p_WC).norm();
      double factor = w.state == core::TrackingState::kInferred ? model.inferred_factor : 1.0;
      // Near the image's edge: the pixel through the lens (of the normalized ray (tan theta_1,
      // -tan theta_2)), its distance to the nearest edge.
      double u_px = 0.0;
      double v_px = 0.0;
      const fusion::ReadingAngles& angles = entry.angles.value();  // the point had them
      core::ProjectToPixel(placement.intrinsics, {angles.tan_theta1, -angles.tan_theta2, 1.0}, u_px,
                           v_px);
      const double edge_px = std::min({u_px + 0.5, placement.intrinsics.width_px - 0.5 - u_px,
                                       v_px + 0.5, placement.intrinsics.height_px - 0.5 - v_px});
      if (edge_px < model.border_px) factor *= model.border_factor;
      joint_views.views.push_back({tracker_point.value(), p_WC,
                                   model.across_mm_per_m * 1e-3 * range_m * factor,
                                   model.along_mm_per_m * 1e-3 * range_m * factor});
      joint_views.times.push_back(entry.capture_time_ns);
      joint_views.sensors.push_back(sensor);
    }

    // Range-only least squares over every sensor with a range (the paper's measurement:
    // r = RangeFromReading), started from the linear solution on the points' side.
    {
      std::vector<fusion::RangeObservation>& ranges = ranges_scratch_;
      std::vector<core::TimeNs>& range_times = times_scratch_;
      ranges.clear();
      range_times.clear();
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      std::uint64_t sensor_set = 0;  // a bit per sensor with a range
      for (const TrackedReading& entry : tracked) {
        if (!entry.range_m) continue;
        const Eigen::Vector3d& p = sensor_constants_[static_cast<std::size_t>(entry.sensor)].p_WC;
        ranges.push_back({p, entry.range_m.value(), 0.01});
        range_times.push_back(entry.capture_time_ns);
        centre += p;
        if (entry.sensor < 64) sensor_set |= std::uint64_t{1} << entry.sensor;
      }
      if (!ranges.empty()) centre /= static_cast<double>(ranges.size());
      const double up = geometry_.point_side == PointSide::kAbovePlane ? 1.0 : -1.0;
      const Eigen::Vector3d hint = centre + Eigen::Vector3d(0.0, 0.0, up);
      // The start's basis depends on the set of sensors alone: made once per set (sensors in
      // index order, as here), unless the rig has more than 64.
      fusion::Expected<Eigen::Vector3d> start = fusion::FusionError::kTooFewViews;
      if (geometry_.sensors.size() <= 64) {
        auto basis = range_start_bases_.find(sensor_set);
        if (basis == range_start_bases_.end()) {
          points_scratch_.clear();
          for (const fusion::RangeObservation& o : ranges) points_scratch_.push_back(o.sensor_W_m);
          basis =
              range_start_bases_.emplace(sensor_set, fusion::MakeRangeStartBasis(points_scratch_))
                  .first;
        }
        start = fusion::RangeStart(ranges, hint, basis->second);
      } else {
        start = fusion::RangeStart(ranges, hint);
      }
      const auto fix = start ? fusion::LeastSquaresRanges(ranges, start.value())
                             : fusion::Expected<fusion::RangeFix>(start.error());
      if (fix && fix.value().p_W_m.allFinite()) {
        emit(joint, kLeastSquares, MeanTime(range_times), fix.value().p_W_m);
      } else {
        if (fix || fix.error() != fusion::FusionError::kTooFewViews) ++counts_.fusion_failures;
        CountFailure("least_squares", joint, FailureName(fix));
      }
    }
  }

  // Left/right swap repair (the tracker labels a side view's legs the wrong way round): per
  // pair of joints, a sensor whose two views fit the others' better exchanged gets them
  // exchanged (RepairSwaps).
  if (multiview_.swap_repair) {
    constexpr std::array<std::pair<core::JointId, core::JointId>, 3> kPairs = {
        {{core::JointId::kHipLeft, core::JointId::kHipRight},
         {core::JointId::kKneeLeft, core::JointId::kKneeRight},
         {core::JointId::kAnkleLeft, core::JointId::kAnkleRight}}};
    for (const auto& [left, right] : kPairs) {
      JointViews& l = joint_views_scratch_[static_cast<std::size_t>(left)];
      JointViews& r = joint_views_scratch_[static_cast<std::size_t>(right)];
      counts_.swaps_repaired += static_cast<std::uint64_t>(
          RepairSwaps(l.views, l.times, l.sensors, r.views, r.times, r.sensors, multiview_.gate_z));
    }
  }

  for (int joint_index = 0; joint_index < core::kJointCount; ++joint_index) {
    const auto joint = static_cast<core::JointId>(joint_index);
    JointViews& joint_views = joint_views_scratch_[static_cast<std::size_t>(joint_index)];
    if (!joint_views.seen) continue;
    std::vector<fusion::View>& views = joint_views.views;
    const std::vector<core::TimeNs>& view_times = joint_views.times;
    // Time alignment: every view moved to the views' mean capture time along the joint's
    // velocity as tracked up to the previous cycle, p_i(t) = p_i + v (t - t_i) (causal: this
    // cycle's views have not entered the filter yet).
    fusion::TrackingFilter& filter = filters_[static_cast<std::size_t>(joint_index)];
    const core::TimeNs fusion_time_ns = MeanTime(view_times);
    const bool aligned =
        multiview_.time_align && filter.started() && !views.empty() &&
        core::NsToSeconds(fusion_time_ns) - filter.time_s() < filter_config_.max_gap_s;
    std::vector<Eigen::Vector3d>& taken_points_W_m = points_scratch_;
    taken_points_W_m.clear();
    for (const fusion::View& view : views) taken_points_W_m.push_back(view.point_W_m);
    if (aligned) {
      for (std::size_t i = 0; i < views.size(); ++i) {
        views[i].point_W_m +=
            core::NsToSeconds(fusion_time_ns - view_times[i]) * filter.velocity_W_m_s();
      }
    }

    // Multi-view fusion of the tracker's joints.
    fusion::MultiviewConfig multiview;
    multiview.gate_z = multiview_.gate_z;
    multiview.min_views = multiview_.min_views;
    const auto fix = fusion::FuseViews(views, multiview);
    if (fix && fix.value().p_W_m.allFinite()) {
      // The views the consensus kept, in time order.
      std::vector<std::size_t>& order = order_scratch_;
      order.clear();
      for (std::size_t i = 0; i < views.size(); ++i) {
        if ((fix.value().dropped >> i & 1U) == 0) order.push_back(i);
      }
      // Aligned views are all at the fusion time; otherwise the kept views' mean time.
      core::TimeNs time_ns = fusion_time_ns;
      if (!aligned) {
        std::vector<core::TimeNs>& used_times = times_scratch_;
        used_times.clear();
        for (const std::size_t i : order) used_times.push_back(view_times[i]);
        time_ns = MeanTime(used_times);
      }
      // The tracking filter, time-aligned: each view the consensus kept updates it at its own
      // frame's capture time, in time order, with its own covariance (so views up to a frame
      // apart are not mixed as if simultaneous); its answer is its position at the estimate's
      // time.
      std::sort(order.begin(), order.end(),
                [&](std::size_t a, std::size_t b) { return view_times[a] < view_times[b]; });
      for (const std::size_t i : order) {
        static_cast<void>(filter.Update(core::NsToSeconds(view_times[i]), taken_points_W_m[i],
                                        fusion::ViewCovariance(views[i])));
      }
      emit(joint, kMultiview, time_ns, fix.value().p_W_m);
      emit(joint, kFiltered, time_ns, filter.PositionAt(core::NsToSeconds(time_ns)));
    } else {
      // Too few views is no failure of the math (like the trilateration's "incomplete").
      if (fix || fix.error() != fusion::FusionError::kTooFewViews) ++counts_.fusion_failures;
      CountFailure("multiview", joint, FailureName(fix));
    }
  }
}

void CycleFusion::CountFailure(const std::string& method, core::JointId joint,
                               const std::string& reason) {
  ++failure_counts_[{method, joint, reason}];
}

}  // namespace trigait::rig
