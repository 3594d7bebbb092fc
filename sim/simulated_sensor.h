#pragma once
// A simulated Kinect v2: the World rendered from the sensor's placement into the frames a real
// driver delivers (core::SensorFrame: uint16 mm depth with Fankhauser noise, device timestamps,
// host receive times, body-tracker joints).
// Timing (true time = the simulation's reference clock):
//   frame k is captured at t_k = phase + k * period_true, period_true = period / (1 + drift 1e-6)
//   (the device oscillator runs fast by drift_ppm, so its nominal period is shorter in true time);
//   device timestamp = round((offset + t_k (1 + drift 1e-6)) / 0.125 ms) mod 2^32 (libfreenect2's
//   tick; 33.333 ms = 266.67 ticks, so frames are 266 or 267 ticks apart);
//   host receive time = the host clock's reading at true time t_k + transfer latency.
// Frames are rendered lazily: only a frame somebody asks for is rendered (the last few are
// cached, so asking twice renders once), only the pixels its client reads (SetDepthDemand), and
// ahead on a pool's workers when given one. The noise of frame k comes from its own random stream
// (seed, k), so a frame's pixels do not depend on which frames were asked for before.
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/clock.h"
#include "core/random.h"
#include "core/sensor_driver.h"
#include "sim/body_tracker.h"
#include "sim/depth_noise.h"
#include "sim/depth_renderer.h"
#include "sim/frame_pool.h"
#include "sim/lens_distortion.h"
#include "sim/tracker_error.h"
#include "sim/world.h"

namespace trigait::sim {

/// A simulated sensor's clock and frame timing.
struct SensorTimingConfig {
  double frame_period_ms = 1000.0 / 30.0;  ///< nominal, on the device clock
  double frame_phase_ms = 0.0;             ///< true time of frame 0
  double device_drift_ppm = 0.0;           ///< device oscillator error (+ = runs fast)
  double device_clock_offset_s = 0.0;      ///< device timestamp at true time 0
  double transfer_latency_ms = 0.0;        ///< device -> host handover delay

  /// A period of 1-1000 ms, a phase of 0-1e6 ms, a drift within +/-1e5 ppm, a device clock
  /// offset of 0-1e6 s, a latency of 0-1000 ms.
  core::ConfigProblems Problems() const;
};

/// A Kinect v2 in the simulated world. Called from one thread (the client's event loop); the
/// World and DepthRenderer it renders with may be shared with other sensors on that thread.
class SimulatedSensor : public core::SensorDriver {
 public:
  /// `world`, `renderer` and the clocks must outlive the sensor. `true_clock` reads the
  /// simulation's true time, `host_clock` the time of the host the sensor is attached to.
  /// Throws std::invalid_argument for a bad timing config (period outside (1, 1000] ms,
  /// |drift| > 1e5 ppm, latency outside [0, 1000) ms, non-finite values) or intrinsics that
  /// do not match the renderer's image size. `tracker_errors` adds the SDK tracker's errors to
  /// the exact joints (TrackerErrorModel; the default adds none).
  SimulatedSensor(World& world, DepthRenderer& renderer, core::SensorPlacement placement,
                  SensorTimingConfig timing, DepthNoiseConfig noise, TrackerConfig tracker,
                  const core::Clock& true_clock, const core::Clock& host_clock, std::uint64_t seed,
                  TrackerErrorModel tracker_errors = TrackerErrorModel{});

  // core::SensorDriver:
  const core::CameraIntrinsics& intrinsics() const override { return placement_.intrinsics; }
  std::shared_ptr<const core::SensorFrame> NewestFrameReceivedBy(
      core::TimeNs host_time_ns) override;
  /// The frames carry the pixels the client reads (DepthImage's contract): all of them, the
  /// windows around the reported joints, or none, and those exactly as a whole frame has them.
  /// A frame observer (SetFrameObserver) gets whole frames whatever the demand.
  void SetDepthDemand(const core::DepthDemand& demand) override { demand_ = demand; }
  std::string Describe() const override;

  /// The interference of the other sensors whose views overlap this one's (none by default;
  /// DepthNoiseConfig::interference).
  void SetInterference(Interference interference) { interference_ = std::move(interference); }
  /// Intervals of true time [start, end) in which the sensor delivers nothing (a USB link
  /// that drops, a driver that hangs): a query then sees the newest frame captured before the
  /// outage began, which ages (the client counts it missing once older than its
  /// max_frame_age_ms). Frames resume at the end.
  void SetOutages(std::vector<std::pair<core::TimeNs, core::TimeNs>> outages_true_ns) {
    outages_true_ns_ = std::move(outages_true_ns);
  }

  /// Called with the frames `observed` picks (by sequence; empty: every frame), whole
  /// whatever the client reads, as they are taken (e.g. to save them); none by default.
  using FrameObserver = std::function<void(const core::SensorFrame&)>;
  using FrameFilter = std::function<bool(std::uint64_t sequence)>;
  void SetFrameObserver(FrameObserver observer, FrameFilter observed = {}) {
    frame_observer_ = std::move(observer);
    observed_ = std::move(observed);
  }

  /// Frames are made ahead on `pool`'s workers (nullptr: each when asked for, here). The pool
  /// must outlive the sensor's requests; the results are the same either way.
  void SetFramePool(FramePool* pool) { pool_ = pool; }
  ~SimulatedSensor() override;
  /// Movable before its first frame is made ahead (a frame in the making refers to the sensor).
  SimulatedSensor(SimulatedSensor&&) = default;

  /// How many frames were taken (lazily: frames nobody asked for are not; frames made ahead
  /// that nobody took are not counted).
  std::uint64_t frames_rendered() const { return frames_rendered_; }
  /// How many of them needed no rendering at all (no consumer of pixels: the render-free mode).
  std::uint64_t frames_without_render() const { return frames_without_render_; }
  /// True capture time of frame `sequence` (for ground truth).
  core::TimeNs FrameTrueTime(std::uint64_t sequence) const;
  /// The device timestamp of frame `sequence`, 0.125 ms ticks, wrapping at 2^32.
  std::uint32_t DeviceTimestampTicks(std::uint64_t sequence) const;
  const core::SensorPlacement& placement() const { return placement_; }

 private:
  std::shared_ptr<const core::SensorFrame> Frame(std::uint64_t sequence, core::TimeNs true_now_ns,
                                                 core::TimeNs host_now_ns);
  // The scratch images of one thread's frames.
  struct Scratch {
    std::vector<float> depth_m;    // the rendered metric depth (through the lens)
    std::vector<float> pinhole_m;  // the pinhole rendering
  };
  struct MadeFrame {
    core::SensorFrame frame;
    bool rendered = false;  // false: the render-free mode (nobody reads a pixel)
  };
  // The depth image, the joints and the device timestamp of frame `sequence` (all but the host
  // receive time), made in `workspace`'s world and renderer: a function of the sequence alone.
  // Thread-safe (reads the sensor's state, writes the workspace and the scratch).
  MadeFrame MakeFrame(std::uint64_t sequence, FrameWorkspace& workspace, Scratch& scratch) const;
  // The newest frame captured by true time `capture_by_ns`, if any.
  std::optional<std::uint64_t> NewestFrameCapturedBy(core::TimeNs capture_by_ns) const;
  // Starts frame `sequence` on the pool, unless it is made or in the making.
  void MakeAhead(std::uint64_t sequence);
  // Whether frame `sequence` is observed; whether it carries every pixel; whether anything
  // reads a pixel of any frame.
  bool Observed(std::uint64_t sequence) const;
  bool WholeFrame(std::uint64_t sequence) const;
  bool ReadsPixels() const;
  // Makes the pixel rays and the lens's map, once (the first frame with pixels).
  void PreparePixels();
  // Renders the true depth of `region` (distorted image pixels) into scratch.depth_m.
  void RenderRegion(FrameWorkspace& workspace, Scratch& scratch,
                    const core::PixelRect& region) const;

  World& world_;
  DepthRenderer& renderer_;
  core::SensorPlacement placement_;
  SensorTimingConfig timing_;
  DepthNoiseConfig noise_;
  TrackerConfig tracker_;
  TrackerErrorModel tracker_errors_;
  const core::Clock& true_clock_;
  const core::Clock& host_clock_;
  std::uint64_t seed_;
  double period_true_ns_ = 0.0;
  core::TimeNs phase_ns_ = 0;
  core::TimeNs latency_ns_ = 0;
  std::deque<std::shared_ptr<const core::SensorFrame>> cache_;  // the last few frames made
  Scratch scratch_;                                             // this thread's scratch images
  PixelRays rays_;  // every pixel's viewing ray, through the lens (for the depth noise)
  // The lens (intrinsics with distortion): render pinhole, then distort (sim/lens_distortion.h).
  std::optional<LensDistortion> lens_;
  core::SensorPlacement render_placement_;  // the placement with the pinhole render intrinsics
  core::CounterRng depth_draws_;            // the depth noise's draws, an item per frame
  core::CounterRng interference_draws_;     // the interference's extra noise, likewise
  core::DepthDemand demand_;                // what the client reads (all until told)
  std::uint64_t frames_rendered_ = 0;
  std::uint64_t frames_without_render_ = 0;
  FrameObserver frame_observer_;
  FrameFilter observed_;
  // Frames made ahead on the pool, in the making or done.
  struct Ahead {
    std::uint64_t sequence = 0;
    std::future<MadeFrame> frame;
    std::shared_ptr<std::atomic<bool>> claimed;  // a thread has started making it
  };
  FramePool* pool_ = nullptr;
  std::vector<Ahead> ahead_;
  bool has_last_query_ = false;
  core::TimeNs last_capture_by_ = 0;
  Interference interference_;
  std::vector<std::pair<core::TimeNs, core::TimeNs>> outages_true_ns_;
};

}  // namespace trigait::sim
