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
// cached, so asking twice renders once). The noise of frame k comes from its own random stream
// (seed, k), so a frame's pixels do not depend on which frames were asked for before.
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/clock.h"
#include "core/random.h"
#include "core/sensor_driver.h"
#include "sim/body_tracker.h"
#include "sim/depth_noise.h"
#include "sim/depth_renderer.h"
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
  std::optional<core::SensorFrame> NewestFrameReceivedBy(core::TimeNs host_time_ns) override;
  /// The frames carry the pixels the client reads (DepthImage's contract): all of them, the
  /// windows around the reported joints, or none, and those exactly as a whole frame has them.
  /// A frame observer (SetFrameObserver) gets whole frames whatever the demand.
  void SetDepthDemand(const core::DepthDemand& demand) override { demand_ = demand; }
  std::string Describe() const override;

  /// The interference of the other sensors whose views overlap this one's (none by default;
  /// DepthNoiseConfig::interference).
  void SetInterference(Interference interference) { interference_ = std::move(interference); }

  /// Called with every frame as it is rendered (e.g. to save it); none by default.
  using FrameObserver = std::function<void(const core::SensorFrame&)>;
  void SetFrameObserver(FrameObserver observer) { frame_observer_ = std::move(observer); }

  /// How many frames were made (lazily: frames nobody asked for are not).
  std::uint64_t frames_rendered() const { return frames_rendered_; }
  /// How many of them needed no rendering at all (no consumer of pixels: the render-free mode).
  std::uint64_t frames_without_render() const { return frames_without_render_; }
  /// True capture time of frame `sequence` (for ground truth).
  core::TimeNs FrameTrueTime(std::uint64_t sequence) const;
  /// The device timestamp of frame `sequence`, 0.125 ms ticks, wrapping at 2^32.
  std::uint32_t DeviceTimestampTicks(std::uint64_t sequence) const;
  const core::SensorPlacement& placement() const { return placement_; }

 private:
  const core::SensorFrame& Frame(std::uint64_t sequence, core::TimeNs true_now_ns,
                                 core::TimeNs host_now_ns);
  // The depth image, the joints and the device timestamp of frame `sequence` (all but the host
  // receive time): a function of the sequence alone.
  core::SensorFrame MakeFrame(std::uint64_t sequence);
  // Makes the pixel rays and the lens's map, once (the first frame with pixels).
  void PreparePixels();
  // Renders the true depth of `region` (distorted image pixels) into depth_m_.
  void RenderRegion(const core::PixelRect& region);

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
  std::deque<core::SensorFrame> cache_;  // the last few rendered frames
  std::vector<float> depth_m_;           // scratch: the rendered metric depth
  PixelRays rays_;  // every pixel's viewing ray, through the lens (for the depth noise)
  // The lens (intrinsics with distortion): render pinhole, then distort (sim/lens_distortion.h).
  std::optional<LensDistortion> lens_;
  core::SensorPlacement render_placement_;  // the placement with the pinhole render intrinsics
  std::vector<float> pinhole_m_;            // scratch: the pinhole rendering
  core::CounterRng depth_draws_;            // the depth noise's draws, an item per frame
  core::CounterRng interference_draws_;     // the interference's extra noise, likewise
  core::DepthDemand demand_;                // what the client reads (all until told)
  std::uint64_t frames_rendered_ = 0;
  std::uint64_t frames_without_render_ = 0;
  FrameObserver frame_observer_;
  Interference interference_;
};

}  // namespace trigait::sim
