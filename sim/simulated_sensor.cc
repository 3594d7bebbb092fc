#include "sim/simulated_sensor.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace trigait::sim {
namespace {

constexpr std::size_t kCachedFrames = 8;  // > 100 ms of frames at 30 fps

}  // namespace

core::ConfigProblems SensorTimingConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("frame_period_ms", frame_period_ms, 1.0, 1000.0)
      .Range("frame_phase_ms", frame_phase_ms, 0.0, 1e6)
      .Range("device_drift_ppm", device_drift_ppm, -1e5, 1e5)
      .Range("device_clock_offset_s", device_clock_offset_s, 0.0, 1e6)
      .Range("transfer_latency_ms", transfer_latency_ms, 0.0, 1000.0);
  return check.problems();
}

SimulatedSensor::SimulatedSensor(World& world, DepthRenderer& renderer,
                                 core::SensorPlacement placement, SensorTimingConfig timing,
                                 DepthNoiseConfig noise, TrackerConfig tracker,
                                 const core::Clock& true_clock, const core::Clock& host_clock,
                                 std::uint64_t seed, TrackerErrorModel tracker_errors)
    : world_(world),
      renderer_(renderer),
      placement_(std::move(placement)),
      timing_(timing),
      noise_(noise),
      tracker_(tracker),
      tracker_errors_(std::move(tracker_errors)),
      true_clock_(true_clock),
      host_clock_(host_clock),
      seed_(seed) {
  const std::string who = "sensor " + placement_.name + ": ";
  core::ThrowIfInvalid("sensor " + placement_.name, timing.Problems());
  core::ThrowIfInvalid("sensor " + placement_.name + ": depth noise", noise.Problems());
  core::ThrowIfInvalid("sensor " + placement_.name + ": tracker", tracker.Problems());
  if (placement_.intrinsics.width_px != renderer.width_px() ||
      placement_.intrinsics.height_px != renderer.height_px()) {
    throw std::invalid_argument(who + "image size does not match the renderer's");
  }
  render_placement_ = placement_;
  rays_ = PixelRays::Of(placement_.intrinsics);
  if (placement_.intrinsics.HasDistortion()) {
    lens_.emplace(placement_.intrinsics, rays_);
    render_placement_.intrinsics = lens_->render_intrinsics();
  }
  period_true_ns_ = timing.frame_period_ms * 1e6 / (1.0 + timing.device_drift_ppm * 1e-6);
  phase_ns_ = core::MsToNs(timing.frame_phase_ms);
  latency_ns_ = core::MsToNs(timing.transfer_latency_ms);
}

core::TimeNs SimulatedSensor::FrameTrueTime(std::uint64_t sequence) const {
  return phase_ns_ + std::llround(static_cast<double>(sequence) * period_true_ns_);
}

std::uint32_t SimulatedSensor::DeviceTimestampTicks(std::uint64_t sequence) const {
  // round((offset + t_k (1 + drift)) / tick) mod 2^32.
  const double device_ns =
      timing_.device_clock_offset_s * 1e9 +
      static_cast<double>(FrameTrueTime(sequence)) * (1.0 + timing_.device_drift_ppm * 1e-6);
  const long long ticks = std::llround(device_ns / static_cast<double>(core::kDeviceTickNs));
  constexpr long long kWrap = 1LL << 32;
  return static_cast<std::uint32_t>(((ticks % kWrap) + kWrap) % kWrap);
}

std::optional<core::SensorFrame> SimulatedSensor::NewestFrameReceivedBy(core::TimeNs host_time_ns) {
  const core::TimeNs host_now = host_clock_.NowNs();
  const core::TimeNs true_now = true_clock_.NowNs();
  if (host_time_ns > host_now) host_time_ns = host_now;
  // The true time of the query (host and true clocks run at the same rate to ~1e-4 over the
  // interval, i.e. ns-accurate for 100 ms).
  const core::TimeNs true_query = true_now - (host_now - host_time_ns);
  const core::TimeNs capture_by = true_query - latency_ns_;
  if (capture_by < phase_ns_) return std::nullopt;
  // The newest k with t_k <= capture_by (rounding of t_k checked both ways).
  auto k = static_cast<std::uint64_t>(
      std::floor(static_cast<double>(capture_by - phase_ns_) / period_true_ns_));
  while (FrameTrueTime(k + 1) <= capture_by) ++k;
  while (k > 0 && FrameTrueTime(k) > capture_by) --k;
  if (FrameTrueTime(k) > capture_by) return std::nullopt;
  return Frame(k, true_now, host_now);
}

const core::SensorFrame& SimulatedSensor::Frame(std::uint64_t sequence, core::TimeNs true_now_ns,
                                                core::TimeNs host_now_ns) {
  for (const core::SensorFrame& frame : cache_) {
    if (frame.sequence == sequence) return frame;
  }
  const core::TimeNs t_k = FrameTrueTime(sequence);
  core::SensorFrame frame;
  frame.sequence = sequence;
  frame.device_timestamp_ticks = DeviceTimestampTicks(sequence);
  // The host clock's reading at true time t_k + latency.
  frame.host_receive_time_ns = host_now_ns - (true_now_ns - (t_k + latency_ns_));

  // Pose the shared world, render, add the Kinect's depth format and noise, track.
  world_.SetTime(t_k);
  if (lens_) {
    renderer_.Render(world_, render_placement_, pinhole_m_);
    lens_->Apply(pinhole_m_, depth_m_);
  } else {
    renderer_.Render(world_, placement_, depth_m_);
  }
  core::Rng rng = core::Rng::Derive(seed_, "depth frame " + std::to_string(sequence));
  MakeKinectDepth(depth_m_, rays_, noise_, rng, frame.depth);
  std::vector<TruePoint> points;
  for (core::JointId joint : world_.tracked_points()) {
    points.push_back({joint, world_.TruePoint(joint)});
  }
  // The optional artefacts: multipath at the feet, the other Kinects' interference.
  if (noise_.multipath.enabled) {
    std::vector<core::Vec3> ankles_W;
    for (const TruePoint& point : points) {
      if (point.joint == core::JointId::kAnkleLeft || point.joint == core::JointId::kAnkleRight) {
        ankles_W.push_back(point.p_W_m);
      }
    }
    AddFootFloorMultipath(noise_.multipath, ankles_W, placement_, rays_, frame.depth);
  }
  const double t_s = core::NsToSeconds(t_k);
  if (interference_.ActiveBeats(t_s) > 0) {
    core::Rng beat_rng =
        core::Rng::Derive(seed_, "interference frame " + std::to_string(sequence));
    interference_.Apply(t_s, beat_rng, frame.depth);
  }
  frame.joints = TrackPoints(points, placement_, depth_m_, tracker_);
  tracker_errors_.Apply(sequence, points, placement_, frame.joints);
  ++frames_rendered_;
  if (frame_observer_) frame_observer_(frame);

  cache_.push_back(std::move(frame));
  if (cache_.size() > kCachedFrames) cache_.pop_front();
  return cache_.back();
}

std::string SimulatedSensor::Describe() const {
  std::ostringstream out;
  out << "simulated " << placement_.name << " (Kinect v2 model, " << placement_.intrinsics.width_px
      << "x" << placement_.intrinsics.height_px << ", period " << timing_.frame_period_ms
      << " ms, drift " << timing_.device_drift_ppm << " ppm, latency "
      << timing_.transfer_latency_ms << " ms)";
  return out.str();
}

}  // namespace trigait::sim
