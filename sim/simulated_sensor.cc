#include "sim/simulated_sensor.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <memory>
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
      seed_(seed),
      depth_draws_(seed, "depth frames"),
      interference_draws_(seed, "interference frames") {
  const std::string who = "sensor " + placement_.name + ": ";
  core::ThrowIfInvalid("sensor " + placement_.name, timing.Problems());
  core::ThrowIfInvalid("sensor " + placement_.name + ": depth noise", noise.Problems());
  core::ThrowIfInvalid("sensor " + placement_.name + ": tracker", tracker.Problems());
  if (placement_.intrinsics.width_px != renderer.width_px() ||
      placement_.intrinsics.height_px != renderer.height_px()) {
    throw std::invalid_argument(who + "image size does not match the renderer's");
  }
  core::ThrowIfInvalid(who + "intrinsics", placement_.intrinsics.Problems());
  render_placement_ = placement_;
  period_true_ns_ = timing.frame_period_ms * 1e6 / (1.0 + timing.device_drift_ppm * 1e-6);
  phase_ns_ = core::MsToNs(timing.frame_phase_ms);
  latency_ns_ = core::MsToNs(timing.transfer_latency_ms);
}

SimulatedSensor::~SimulatedSensor() {
  // A frame in the making on a worker refers to this sensor: wait for it.
  for (Ahead& a : ahead_) {
    if (a.frame.valid()) a.frame.wait();
  }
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

std::optional<std::uint64_t> SimulatedSensor::NewestFrameCapturedBy(
    core::TimeNs capture_by_ns) const {
  if (capture_by_ns < phase_ns_) return std::nullopt;
  // The newest k with t_k <= capture_by (rounding of t_k checked both ways).
  auto k = static_cast<std::uint64_t>(
      std::floor(static_cast<double>(capture_by_ns - phase_ns_) / period_true_ns_));
  while (FrameTrueTime(k + 1) <= capture_by_ns) ++k;
  while (k > 0 && FrameTrueTime(k) > capture_by_ns) --k;
  if (FrameTrueTime(k) > capture_by_ns) return std::nullopt;
  return k;
}

std::shared_ptr<const core::SensorFrame> SimulatedSensor::NewestFrameReceivedBy(
    core::TimeNs host_time_ns) {
  const core::TimeNs host_now = host_clock_.NowNs();
  const core::TimeNs true_now = true_clock_.NowNs();
  if (host_time_ns > host_now) host_time_ns = host_now;
  // The true time of the query (host and true clocks run at the same rate to ~1e-4 over the
  // interval, i.e. ns-accurate for 100 ms).
  const core::TimeNs true_query = true_now - (host_now - host_time_ns);
  core::TimeNs capture_by = true_query - latency_ns_;
  // In an outage: nothing captured since it began has arrived.
  for (const auto& [start_ns, end_ns] : outages_true_ns_) {
    if (capture_by >= start_ns && capture_by < end_ns) capture_by = start_ns - 1;
  }
  const std::optional<std::uint64_t> newest = NewestFrameCapturedBy(capture_by);
  if (!newest) return nullptr;
  const std::uint64_t k = *newest;
  std::shared_ptr<const core::SensorFrame> frame = Frame(k, true_now, host_now);
  // The client asks at a steady rate: the frame of the next query, one interval on, is made
  // ahead on a worker (if there are workers; which frames are made ahead changes the wall time
  // alone).
  // (A frame without pixels costs less than handing it to a worker: made when asked.)
  if (pool_ != nullptr && ReadsPixels() && has_last_query_ && capture_by > last_capture_by_) {
    constexpr int kQueriesAhead = 2;  // enough to keep a worker and this thread busy
    for (int ahead = 1; ahead <= kQueriesAhead; ++ahead) {
      const core::TimeNs next_capture_by = capture_by + ahead * (capture_by - last_capture_by_);
      const std::optional<std::uint64_t> next = NewestFrameCapturedBy(next_capture_by);
      if (next && *next > k) MakeAhead(*next);
    }
  }
  has_last_query_ = true;
  last_capture_by_ = capture_by;
  return frame;
}

std::shared_ptr<const core::SensorFrame> SimulatedSensor::Frame(std::uint64_t sequence,
                                                                core::TimeNs true_now_ns,
                                                                core::TimeNs host_now_ns) {
  for (const auto& frame : cache_) {
    if (frame->sequence == sequence) return frame;
  }
  if (ReadsPixels()) PreparePixels();
  // Made ahead on a worker (waited for if still in the making), or made here.
  MadeFrame made;
  FrameWorkspace own{world_, renderer_};
  const auto ahead = std::find_if(ahead_.begin(), ahead_.end(),
                                  [sequence](const Ahead& a) { return a.sequence == sequence; });
  if (ahead == ahead_.end()) {
    made = MakeFrame(sequence, own, scratch_);
  } else if (!ahead->claimed->exchange(true)) {
    // Not started yet: made here, beside the workers (the worker that gets to it skips it).
    ahead_.erase(ahead);
    made = MakeFrame(sequence, own, scratch_);
  } else {
    // A worker is making it: meanwhile this thread makes other frames waiting in the pool.
    while (ahead->frame.wait_for(std::chrono::seconds(0)) != std::future_status::ready &&
           pool_->RunOneHere(own)) {
    }
    made = ahead->frame.get();
    ahead_.erase(ahead);
  }
  // Frames made ahead that nobody will take (older than this one) are dropped.
  std::erase_if(ahead_, [&](Ahead& a) {
    if (a.sequence >= sequence) return false;
    if (a.claimed->exchange(true)) a.frame.wait();  // a worker has it: let it finish
    return true;
  });
  core::SensorFrame& frame = made.frame;
  // The host clock's reading at true time t_k + latency.
  frame.host_receive_time_ns =
      host_now_ns - (true_now_ns - (FrameTrueTime(sequence) + latency_ns_));
  ++frames_rendered_;
  if (!made.rendered) ++frames_without_render_;
  if (Observed(sequence)) frame_observer_(frame);
  cache_.push_back(std::make_shared<const core::SensorFrame>(std::move(frame)));
  if (cache_.size() > kCachedFrames) cache_.pop_front();
  return cache_.back();
}

void SimulatedSensor::MakeAhead(std::uint64_t sequence) {
  if (pool_ == nullptr) return;
  for (const auto& frame : cache_) {
    if (frame->sequence == sequence) return;
  }
  for (const Ahead& a : ahead_) {
    if (a.sequence == sequence) return;
  }
  auto promise = std::make_shared<std::promise<MadeFrame>>();
  auto claimed = std::make_shared<std::atomic<bool>>(false);
  ahead_.push_back({sequence, promise->get_future(), claimed});
  pool_->Submit([this, sequence, promise, claimed](FrameWorkspace& workspace) {
    // Whoever claims the frame first makes it: this worker, or the sensor's own thread when it
    // needs the frame before a worker got to it.
    if (claimed->exchange(true)) return;
    // Each worker thread's own scratch images (one per thread, shared by the sensors).
    thread_local Scratch scratch;
    try {
      promise->set_value(MakeFrame(sequence, workspace, scratch));
    } catch (...) {
      promise->set_exception(std::current_exception());
    }
  });
}

void SimulatedSensor::PreparePixels() {
  // The pixel rays (and the lens's map) take a tenth of a second per sensor (OpenCV's
  // undistortPoints on every pixel): made for the first frame with pixels, never in the
  // render-free mode. Read-only afterwards, so shared by the workers.
  if (!rays_.x_over_z.empty()) return;
  rays_ = PixelRays::Of(placement_.intrinsics);
  if (placement_.intrinsics.HasDistortion()) {
    lens_.emplace(placement_.intrinsics, rays_);
    render_placement_.intrinsics = lens_->render_intrinsics();
  }
}

void SimulatedSensor::RenderRegion(FrameWorkspace& workspace, Scratch& scratch,
                                   const core::PixelRect& region) const {
  if (lens_) {
    workspace.renderer.Render(workspace.world, render_placement_, scratch.pinhole_m,
                              lens_->SourceRect(region));
    lens_->Apply(scratch.pinhole_m, scratch.depth_m, region);
  } else {
    workspace.renderer.Render(workspace.world, placement_, scratch.depth_m, region);
  }
}

bool SimulatedSensor::Observed(std::uint64_t sequence) const {
  return frame_observer_ && (!observed_ || observed_(sequence));
}

bool SimulatedSensor::WholeFrame(std::uint64_t sequence) const {
  return Observed(sequence) || demand_.kind == core::DepthDemand::Kind::kAll;
}

bool SimulatedSensor::ReadsPixels() const {
  return frame_observer_ || demand_.kind != core::DepthDemand::Kind::kNone ||
         tracker_.mode == TrackerConfig::Mode::kOcclusion;
}

SimulatedSensor::MadeFrame SimulatedSensor::MakeFrame(std::uint64_t sequence,
                                                      FrameWorkspace& workspace,
                                                      Scratch& scratch) const {
  const core::TimeNs t_k = FrameTrueTime(sequence);
  MadeFrame made;
  core::SensorFrame& frame = made.frame;
  frame.sequence = sequence;
  frame.device_timestamp_ticks = DeviceTimestampTicks(sequence);

  // The true points (the whole model is posed only to render).
  World& world = workspace.world;
  std::vector<TruePoint> points;
  for (core::JointId joint : world.tracked_points()) {
    points.push_back({joint, world.TruePointAt(joint, t_k)});
  }
  const int w = placement_.intrinsics.width_px;
  const int h = placement_.intrinsics.height_px;
  const core::PixelRect whole = core::PixelRect::Whole(w, h);

  // Which pixels somebody reads: every one (an observer, or a client that reads them all), the
  // windows around the reported joints, or none; the occlusion tracker reads the true depth
  // at the true joints' pixels. (Stale pixels of the scratch image are never read: only those
  // of the regions rendered for this frame are.)
  const bool whole_frame = WholeFrame(sequence);
  const bool windows = !whole_frame && demand_.kind == core::DepthDemand::Kind::kAroundJoints;
  const bool occlusion = tracker_.mode == TrackerConfig::Mode::kOcclusion;
  if (ReadsPixels() && scratch.depth_m.size() != rays_.x_over_z.size()) {
    scratch.depth_m.assign(rays_.x_over_z.size(), 0.0f);
  }
  // The window around pixel (u, v): the demand's patch centred at its rounded position, a pixel
  // to spare on each side for either rounding of a half.
  const int half_px = demand_.window_px / 2 + 1;
  auto window_at = [&](double u_px, double v_px, int extra_px) {
    const int u = static_cast<int>(std::floor(u_px + 0.5));
    const int v = static_cast<int>(std::floor(v_px + 0.5));
    const int half = (windows ? half_px : 0) + extra_px;
    return core::PixelRect{u - half, v - half, u + half, v + half}.Grown(0, w, h);
  };

  // The true depth: all of it, or first around the true joints (with room for the reported
  // joints' windows: the tracker's errors move them), and no render when nobody reads any.
  core::PixelRect rendered;
  if (whole_frame) {
    rendered = whole;
  } else if (windows || occlusion) {
    constexpr int kRoomForTrackerErrorsPx = 24;
    const core::CameraFrame camera(placement_);
    for (const TruePoint& point : points) {
      const core::Vec3 p_C = camera.ToCamera(point.p_W_m);
      if (!(p_C.z > 0.0)) continue;
      double u = 0.0, v = 0.0;
      core::ProjectToPixel(placement_.intrinsics, p_C, u, v);
      if (!placement_.intrinsics.ContainsPixel(u, v)) continue;
      rendered = rendered.Union(window_at(u, v, 2 + (windows ? kRoomForTrackerErrorsPx : 0)));
    }
  }
  made.rendered = !rendered.Empty();
  if (made.rendered) world.SetTime(t_k);
  if (made.rendered) RenderRegion(workspace, scratch, rendered);

  // The tracker and its errors.
  frame.joints = TrackPoints(points, placement_, scratch.depth_m, tracker_);
  tracker_errors_.Apply(sequence, points, placement_, frame.joints);

  // The Kinect's depth format and noise on the pixels read.
  const core::CounterRng draws = depth_draws_.ForItem(sequence);
  if (whole_frame) {
    MakeKinectDepth(scratch.depth_m, rays_, noise_, draws, frame.depth);
  } else if (windows) {
    std::vector<core::PixelRect> joint_windows;
    core::PixelRect needed;
    for (const core::TrackedJoint& joint : frame.joints) {
      if (!placement_.intrinsics.ContainsPixel(joint.u_px, joint.v_px)) continue;
      joint_windows.push_back(window_at(joint.u_px, joint.v_px, 0));
      needed = needed.Union(joint_windows.back().Grown(2, w, h));
    }
    // Rarely the errors move a joint farther than the room left: render what is missing.
    if (!rendered.Contains(needed)) {
      world.SetTime(t_k);
      RenderRegion(workspace, scratch, needed.Union(rendered));
    }
    MakeKinectDepthIn(joint_windows, scratch.depth_m, rays_, noise_, draws, frame.depth);
  }
  if (frame.depth.depth_mm.empty()) return made;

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
    interference_.Apply(t_s, interference_draws_.ForItem(sequence), frame.depth);
  }
  return made;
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
