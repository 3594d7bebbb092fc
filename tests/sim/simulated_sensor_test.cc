#include "sim/simulated_sensor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

namespace trigait::sim {
namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::TimeNs;

class FakeClock : public core::Clock {
 public:
  TimeNs NowNs() const override { return now_ns; }
  TimeNs now_ns = 0;
};

World& BoardWorld() {
  static World world([] {
    SceneConfig config;
    config.kind = SceneConfig::Kind::kStaticBoard;
    return config;
  }());
  return world;
}
DepthRenderer& Renderer() {
  static DepthRenderer renderer(BoardWorld(), 512, 424);
  return renderer;
}

core::SensorPlacement K1() {
  core::SensorPlacement sensor;
  sensor.name = "k1";
  sensor.p_WC_m = {0.915, 0.5, 0.41};
  sensor.yaw_deg = 90.0;
  return sensor;
}

struct Rig {
  FakeClock true_clock, host_clock;
  SimulatedSensor Make(SensorTimingConfig timing, std::uint64_t seed = 1) {
    return SimulatedSensor(BoardWorld(), Renderer(), K1(), timing, DepthNoiseConfig{},
                           TrackerConfig{}, true_clock, host_clock, seed);
  }
};

TEST(SimulatedSensorTest, FrameTimingAndDeviceTicks) {
  Rig rig;
  SensorTimingConfig timing;
  timing.device_clock_offset_s = 3.2;
  SimulatedSensor sensor = rig.Make(timing);
  for (std::uint64_t k = 1; k < 3000; ++k) {
    const std::uint32_t delta = sensor.DeviceTimestampTicks(k) - sensor.DeviceTimestampTicks(k - 1);
    EXPECT_TRUE(delta == 266 || delta == 267) << k << ": " << delta;
  }
  EXPECT_EQ(sensor.DeviceTimestampTicks(0), 25600u);  // 3.2 s / 0.125 ms
  // Mean period 33.333 ms.
  EXPECT_NEAR(core::NsToMs(sensor.FrameTrueTime(3000) - sensor.FrameTrueTime(0)) / 3000, 33.3333,
              1e-4);
  EXPECT_NEAR(
      static_cast<double>(sensor.DeviceTimestampTicks(3000) - sensor.DeviceTimestampTicks(0)) /
          3000,
      266.6667, 1e-3);
}

TEST(SimulatedSensorTest, DriftAndWrap) {
  Rig rig;
  SensorTimingConfig timing;
  timing.device_drift_ppm = 100.0;  // runs fast: a true period of 33.3300 ms
  timing.device_clock_offset_s = (4294967296.0 - 1000.0) * 0.125e-3;  // wraps after ~4 frames
  SimulatedSensor sensor = rig.Make(timing);
  EXPECT_NEAR(core::NsToMs(sensor.FrameTrueTime(30000) - sensor.FrameTrueTime(0)) / 30000,
              (1000.0 / 30.0) / 1.0001, 1e-6);
  for (std::uint64_t k = 1; k < 100; ++k) {
    const std::uint32_t delta = sensor.DeviceTimestampTicks(k) - sensor.DeviceTimestampTicks(k - 1);
    EXPECT_TRUE(delta == 266 || delta == 267) << k << ": " << delta;
  }
  // Wrapped: frame 10 is at true 333.300003 ms, 333.333333 ms on the device clock = 2666.67
  // ticks after the offset's 2^32 - 1000, i.e. 1667 after the wrap.
  EXPECT_EQ(sensor.DeviceTimestampTicks(10), 1667u);
}

TEST(SimulatedSensorTest, NewestFrameAndHostTimes) {
  Rig rig;
  SensorTimingConfig timing;
  timing.frame_phase_ms = 5.0;
  timing.transfer_latency_ms = 2.0;
  SimulatedSensor sensor = rig.Make(timing);
  rig.host_clock.now_ns = 1000 * kNsPerS;  // host clock = true + 1000 s
  rig.true_clock.now_ns = 0;
  EXPECT_FALSE(sensor.NewestFrameReceivedBy(rig.host_clock.now_ns) != nullptr);
  rig.true_clock.now_ns = 6 * kNsPerMs;  // frame 0 captured at 5 ms, received at 7 ms
  rig.host_clock.now_ns = 1000 * kNsPerS + 6 * kNsPerMs;
  EXPECT_FALSE(sensor.NewestFrameReceivedBy(rig.host_clock.now_ns) != nullptr);
  rig.true_clock.now_ns = 100 * kNsPerMs;
  rig.host_clock.now_ns = 1000 * kNsPerS + 100 * kNsPerMs;
  auto frame = sensor.NewestFrameReceivedBy(rig.host_clock.now_ns);
  ASSERT_TRUE(frame != nullptr);
  // 5 + 2 * 33.333 + 2 = 73.67 ms <= 100 ms < 107 ms: frame 2.
  EXPECT_EQ(frame->sequence, 2u);
  EXPECT_EQ(frame->host_receive_time_ns, 1000 * kNsPerS + sensor.FrameTrueTime(2) + 2 * kNsPerMs);
  // Asking for a past moment: the frame received by then.
  frame = sensor.NewestFrameReceivedBy(rig.host_clock.now_ns - 30 * kNsPerMs);
  ASSERT_TRUE(frame != nullptr);
  EXPECT_EQ(frame->sequence, 1u);
  // The future is clamped to now.
  frame = sensor.NewestFrameReceivedBy(rig.host_clock.now_ns + kNsPerS);
  EXPECT_EQ(frame->sequence, 2u);
  // Exactly at the receive time of frame 3.
  const TimeNs receive_3 = sensor.FrameTrueTime(3) + 2 * kNsPerMs;
  rig.true_clock.now_ns = receive_3;
  rig.host_clock.now_ns = 1000 * kNsPerS + receive_3;
  EXPECT_EQ(sensor.NewestFrameReceivedBy(rig.host_clock.now_ns)->sequence, 3u);
  EXPECT_EQ(sensor.NewestFrameReceivedBy(rig.host_clock.now_ns - 1)->sequence, 2u);
}

TEST(SimulatedSensorTest, RendersLazily) {
  Rig rig;
  SimulatedSensor sensor = rig.Make(SensorTimingConfig{});
  rig.true_clock.now_ns = rig.host_clock.now_ns = 40 * kNsPerMs;
  EXPECT_EQ(sensor.frames_rendered(), 0u);
  sensor.NewestFrameReceivedBy(rig.host_clock.now_ns);
  sensor.NewestFrameReceivedBy(rig.host_clock.now_ns);
  rig.true_clock.now_ns = rig.host_clock.now_ns = 60 * kNsPerMs;  // still frame 1
  sensor.NewestFrameReceivedBy(rig.host_clock.now_ns);
  EXPECT_EQ(sensor.frames_rendered(), 1u);
  rig.true_clock.now_ns = rig.host_clock.now_ns = 10 * kNsPerS;  // 300 frames later
  const auto frame = sensor.NewestFrameReceivedBy(rig.host_clock.now_ns);
  EXPECT_EQ(frame->sequence, 300u);
  EXPECT_EQ(sensor.frames_rendered(), 2u);
}

TEST(SimulatedSensorTest, FrameContent) {
  Rig rig;
  SimulatedSensor sensor = rig.Make(SensorTimingConfig{});
  rig.true_clock.now_ns = rig.host_clock.now_ns = kNsPerS;
  const auto frame = sensor.NewestFrameReceivedBy(kNsPerS);
  ASSERT_TRUE(frame != nullptr);
  EXPECT_EQ(frame->depth.width_px, 512);
  EXPECT_EQ(frame->depth.height_px, 424);
  // The board's face 3.55 m away at the principal point, with ~3 mm noise.
  EXPECT_NEAR(frame->depth.At(255, 205), 3550, 20);
  ASSERT_EQ(frame->joints.size(), 1u);
  EXPECT_EQ(frame->joints[0].joint, core::JointId::kTarget);
  EXPECT_EQ(frame->joints[0].state, core::TrackingState::kTracked);
  EXPECT_NEAR(frame->joints[0].p_CJ_m.z, 3.555, 1e-9);
  EXPECT_NE(sensor.Describe().find("k1"), std::string::npos);
}

TEST(SimulatedSensorTest, Determinism) {
  Rig rig;
  rig.true_clock.now_ns = rig.host_clock.now_ns = 2 * kNsPerS;
  SimulatedSensor a = rig.Make(SensorTimingConfig{}, 7);
  SimulatedSensor b = rig.Make(SensorTimingConfig{}, 7);
  SimulatedSensor c = rig.Make(SensorTimingConfig{}, 8);
  // b first renders an earlier frame: frame noise must not depend on the request history.
  b.NewestFrameReceivedBy(kNsPerS);
  const auto fa = a.NewestFrameReceivedBy(2 * kNsPerS);
  const auto fb = b.NewestFrameReceivedBy(2 * kNsPerS);
  const auto fc = c.NewestFrameReceivedBy(2 * kNsPerS);
  ASSERT_TRUE(fa && fb && fc);
  EXPECT_EQ(fa->depth.depth_mm, fb->depth.depth_mm);
  EXPECT_NE(fa->depth.depth_mm, fc->depth.depth_mm);
}

TEST(SimulatedSensorTest, RecentFramesComeFromTheCacheAndEvictedOnesReRenderIdentically) {
  Rig rig;
  SimulatedSensor sensor = rig.Make(SensorTimingConfig{});
  EXPECT_EQ(sensor.intrinsics().width_px, 512);
  EXPECT_EQ(sensor.placement().name, "k1");
  // Frames 0..4, each asked for 1 ms after its capture.
  std::vector<core::SensorFrame> frames;
  for (std::uint64_t k = 0; k < 5; ++k) {
    rig.true_clock.now_ns = rig.host_clock.now_ns = sensor.FrameTrueTime(k) + kNsPerMs;
    const auto frame = sensor.NewestFrameReceivedBy(rig.host_clock.now_ns);
    ASSERT_TRUE(frame != nullptr);
    ASSERT_EQ(frame->sequence, k);
    frames.push_back(*frame);
  }
  EXPECT_EQ(sensor.frames_rendered(), 5u);
  // 100 ms back from frame 4's moment (134.3 ms): frame 1 (33.3 ms), from the cache.
  const auto past = sensor.NewestFrameReceivedBy(rig.host_clock.now_ns - 100 * kNsPerMs);
  ASSERT_TRUE(past != nullptr);
  EXPECT_EQ(past->sequence, 1u);
  EXPECT_EQ(past->depth.depth_mm, frames[1].depth.depth_mm);
  EXPECT_EQ(sensor.frames_rendered(), 5u);
  // Ten frames later frame 1 has left the cache (8 frames): asked for again (400 ms back, more
  // than the 100 ms the driver promises, still answered) it is rendered once more, with the
  // same pixels, since its noise stream is its own.
  for (std::uint64_t k = 5; k < 15; ++k) {
    rig.true_clock.now_ns = rig.host_clock.now_ns = sensor.FrameTrueTime(k) + kNsPerMs;
    ASSERT_TRUE(sensor.NewestFrameReceivedBy(rig.host_clock.now_ns) != nullptr);
  }
  EXPECT_EQ(sensor.frames_rendered(), 15u);
  const auto again = sensor.NewestFrameReceivedBy(sensor.FrameTrueTime(1) + kNsPerMs);
  ASSERT_TRUE(again != nullptr);
  EXPECT_EQ(again->sequence, 1u);
  EXPECT_EQ(sensor.frames_rendered(), 16u);
  EXPECT_EQ(again->depth.depth_mm, frames[1].depth.depth_mm);
  EXPECT_EQ(again->device_timestamp_ticks, frames[1].device_timestamp_ticks);
  EXPECT_EQ(again->host_receive_time_ns, frames[1].host_receive_time_ns);
}

// With the tracker's errors on, the board's centre is reported off its true position (the
// camera frame), frame by frame differently, and a frame rendered again reports the same.
TEST(SimulatedSensorTest, TrackerErrorsMoveTheReportedJointDeterministically) {
  FakeClock true_clock, host_clock;
  TrackerErrorConfig errors;
  errors.enabled = true;
  errors.outliers = errors.body_loss = false;
  auto make = [&](std::uint64_t seed) {
    return SimulatedSensor(BoardWorld(), Renderer(), K1(), SensorTimingConfig{}, DepthNoiseConfig{},
                           TrackerConfig{}, true_clock, host_clock, seed,
                           TrackerErrorModel(errors, 7, seed));
  };
  SimulatedSensor sensor = make(1);
  SimulatedSensor exact(BoardWorld(), Renderer(), K1(), SensorTimingConfig{}, DepthNoiseConfig{},
                        TrackerConfig{}, true_clock, host_clock, 1);
  std::vector<core::Vec3> reported;
  for (std::uint64_t k = 0; k < 12; ++k) {
    true_clock.now_ns = host_clock.now_ns = sensor.FrameTrueTime(k) + kNsPerMs;
    const auto frame = sensor.NewestFrameReceivedBy(host_clock.now_ns);
    const auto truth = exact.NewestFrameReceivedBy(host_clock.now_ns);
    ASSERT_TRUE(frame != nullptr && truth != nullptr);
    ASSERT_EQ(frame->joints.size(), 1u);
    ASSERT_EQ(truth->joints.size(), 1u);
    const double error_m = (frame->joints[0].p_CJ_m - truth->joints[0].p_CJ_m).Norm();
    // Offsets and jitter of the target at 3.6 m: millimetres to a few centimetres.
    EXPECT_GT(error_m, 1e-4) << k;
    EXPECT_LT(error_m, 0.2) << k;
    reported.push_back(frame->joints[0].p_CJ_m);
  }
  EXPECT_NE(reported[0], reported[1]);
  // Frame 1 left the 8-frame cache: rendered again, it reports the same joint.
  const auto again = sensor.NewestFrameReceivedBy(sensor.FrameTrueTime(1) + kNsPerMs);
  ASSERT_TRUE(again != nullptr);
  ASSERT_EQ(again->sequence, 1u);
  EXPECT_EQ(again->joints[0].p_CJ_m, reported[1]);
  // Another sensor seed, another report.
  SimulatedSensor other = make(2);
  const auto other_frame = other.NewestFrameReceivedBy(sensor.FrameTrueTime(1) + kNsPerMs);
  ASSERT_TRUE(other_frame != nullptr);
  EXPECT_NE(other_frame->joints[0].p_CJ_m, reported[1]);
}

TEST(SimulatedSensorTest, RejectsBadConfig) {
  Rig rig;
  SensorTimingConfig timing;
  timing.frame_period_ms = 0.0;
  EXPECT_THROW(rig.Make(timing), std::invalid_argument);
  timing = SensorTimingConfig{};
  timing.transfer_latency_ms = -1.0;
  EXPECT_THROW(rig.Make(timing), std::invalid_argument);
  core::SensorPlacement small = K1();
  small.intrinsics.width_px = 100;
  EXPECT_THROW(
      SimulatedSensor(BoardWorld(), Renderer(), small, SensorTimingConfig{}, DepthNoiseConfig{},
                      TrackerConfig{}, rig.true_clock, rig.host_clock, 1),
      std::invalid_argument);
}

// The walking mannequin in front of the sensor: six joints, mostly Tracked.
TEST(SimulatedSensorTest, WalkingMannequinJoints) {
  World world(SceneConfig{});
  DepthRenderer renderer(world, 512, 424);
  FakeClock true_clock, host_clock;
  core::SensorPlacement placement = K1();
  placement.p_WC_m = {0.915, 1.0, 0.6};
  SimulatedSensor sensor(world, renderer, placement, SensorTimingConfig{}, DepthNoiseConfig{},
                         TrackerConfig{}, true_clock, host_clock, 3);
  true_clock.now_ns = host_clock.now_ns = 500 * kNsPerMs;  // the pelvis ~3.2 m away
  const auto frame = sensor.NewestFrameReceivedBy(host_clock.now_ns);
  ASSERT_TRUE(frame != nullptr);
  ASSERT_EQ(frame->joints.size(), 6u);
  int tracked = 0;
  for (const auto& joint : frame->joints) tracked += joint.state == core::TrackingState::kTracked;
  EXPECT_GE(tracked, 3);
  // Ground truth at the frame's true time matches the reported camera-space joint.
  const core::Vec3 p = core::WorldToCamera(
      placement,
      world.TruePointAt(core::JointId::kKneeLeft, sensor.FrameTrueTime(frame->sequence)));
  EXPECT_NEAR((p - frame->joints[2].p_CJ_m).Norm(), 0.0, 1e-12);
}

// A walking mannequin seen by paper_walk's k1 (tilted, the factory lens), frames 30-89.
struct WalkRig {
  World world{SceneConfig{}};
  DepthRenderer renderer{world, 512, 424};
  FakeClock true_clock, host_clock;
  core::SensorPlacement placement = [] {
    core::SensorPlacement sensor;
    sensor.name = "k1";
    sensor.p_WC_m = {0.0, 0.0, 2.2};
    sensor.yaw_deg = 48.0;
    sensor.pitch_deg = -28.0;
    sensor.intrinsics.k1 = 0.0905;  // a lens, so that the windows go through the remap
    sensor.intrinsics.k2 = -0.272;
    sensor.intrinsics.k3 = 0.0979;
    return sensor;
  }();
  SimulatedSensor Make(TrackerConfig tracker = TrackerConfig{}) {
    DepthNoiseConfig noise;
    noise.interference.enabled = true;  // every frame disturbed: its draws are per pixel too
    noise.interference.duty = 1.0;
    noise.multipath.enabled = true;
    SimulatedSensor sensor(world, renderer, placement, SensorTimingConfig{}, noise, tracker,
                           true_clock, host_clock, 5,
                           TrackerErrorModel(TrackerErrorConfig{}, 1, 5));
    sensor.SetInterference(Interference(noise.interference, {0.0}));
    return sensor;
  }
  std::shared_ptr<const core::SensorFrame> At(SimulatedSensor& sensor, std::uint64_t frame) {
    true_clock.now_ns = host_clock.now_ns = sensor.FrameTrueTime(frame);
    return sensor.NewestFrameReceivedBy(host_clock.now_ns);
  }
};

// The depth demand: with windows, every window pixel is exactly the whole frame's (noise,
// flying pixels, the edge filter, multipath, interference) and every other pixel 0; the joints
// are the same. With none (and the ideal tracker, which reads no depth), no image and no render.
TEST(SimulatedSensorTest, AFrameCarriesThePixelsItsClientReadsExactlyAsAWholeFrameHasThem) {
  WalkRig rig;
  SimulatedSensor whole = rig.Make();
  SimulatedSensor windowed = rig.Make();
  windowed.SetDepthDemand({core::DepthDemand::Kind::kAroundJoints, 20});
  int windows_checked = 0;
  for (std::uint64_t k = 30; k < 90; k += 3) {
    const auto a = rig.At(whole, k);
    const auto b = rig.At(windowed, k);
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->joints.size(), b->joints.size());
    for (std::size_t j = 0; j < a->joints.size(); ++j) {
      EXPECT_EQ(a->joints[j].u_px, b->joints[j].u_px);
      EXPECT_EQ(a->joints[j].state, b->joints[j].state);
    }
    EXPECT_TRUE(a->depth.windows.empty());
    if (b->joints.empty()) continue;
    ASSERT_EQ(b->depth.depth_mm.size(), a->depth.depth_mm.size());
    // Each joint's 20 x 20 patch (rounded centre, -10..+9) lies in a window.
    for (const core::TrackedJoint& joint : b->joints) {
      const int u = static_cast<int>(std::lround(joint.u_px));
      const int v = static_cast<int>(std::lround(joint.v_px));
      if (u < 0 || v < 0 || u >= 512 || v >= 424) continue;
      const core::PixelRect patch =
          core::PixelRect{u - 10, v - 10, u + 9, v + 9}.Grown(0, 512, 424);
      EXPECT_TRUE(std::any_of(b->depth.windows.begin(), b->depth.windows.end(),
                              [&](const core::PixelRect& w) { return w.Contains(patch); }));
    }
    for (int v = 0; v < 424; ++v) {
      for (int u = 0; u < 512; ++u) {
        const bool in_window =
            std::any_of(b->depth.windows.begin(), b->depth.windows.end(),
                        [&](const core::PixelRect& w) { return w.Contains(u, v); });
        ASSERT_EQ(b->depth.At(u, v), in_window ? a->depth.At(u, v) : 0)
            << "frame " << k << " pixel " << u << "," << v;
      }
    }
    windows_checked += static_cast<int>(b->depth.windows.size());
  }
  EXPECT_GE(windows_checked, 5 * 6);  // at least 5 frames with the body in view

  // No pixels read: no render with the ideal tracker; the occlusion tracker renders around the
  // true joints alone and gives the whole frame's states.
  TrackerConfig ideal;
  ideal.mode = TrackerConfig::Mode::kIdeal;
  SimulatedSensor render_free = rig.Make(ideal);
  render_free.SetDepthDemand({core::DepthDemand::Kind::kNone, 0});
  SimulatedSensor ideal_whole = rig.Make(ideal);
  SimulatedSensor occlusion_only = rig.Make();
  occlusion_only.SetDepthDemand({core::DepthDemand::Kind::kNone, 0});
  for (std::uint64_t k = 30; k < 60; k += 3) {
    const auto free_frame = rig.At(render_free, k);
    const auto ideal_frame = rig.At(ideal_whole, k);
    const auto occluded = rig.At(occlusion_only, k);
    const auto reference = rig.At(whole, k);
    ASSERT_TRUE(free_frame && ideal_frame && occluded && reference);
    EXPECT_EQ(free_frame->depth.width_px, 0);
    EXPECT_TRUE(free_frame->depth.depth_mm.empty());
    EXPECT_EQ(occluded->depth.width_px, 0);
    ASSERT_EQ(free_frame->joints.size(), ideal_frame->joints.size());
    for (std::size_t j = 0; j < free_frame->joints.size(); ++j) {
      EXPECT_EQ(free_frame->joints[j].p_CJ_m.x, ideal_frame->joints[j].p_CJ_m.x);
      EXPECT_EQ(free_frame->joints[j].state, ideal_frame->joints[j].state);
    }
    ASSERT_EQ(occluded->joints.size(), reference->joints.size());
    for (std::size_t j = 0; j < occluded->joints.size(); ++j) {
      EXPECT_EQ(occluded->joints[j].state, reference->joints[j].state);
      EXPECT_EQ(occluded->joints[j].p_CJ_m.z, reference->joints[j].p_CJ_m.z);
    }
  }
  EXPECT_EQ(render_free.frames_without_render(), render_free.frames_rendered());
  EXPECT_EQ(ideal_whole.frames_without_render(), 0u);
  EXPECT_EQ(occlusion_only.frames_without_render(), 0u);
  // An observer wants whole frames, whatever the client reads.
  SimulatedSensor observed = rig.Make();
  observed.SetDepthDemand({core::DepthDemand::Kind::kNone, 0});
  int observed_frames = 0;
  observed.SetFrameObserver([&](const core::SensorFrame& frame) {
    EXPECT_EQ(frame.depth.width_px, 512);
    EXPECT_TRUE(frame.depth.windows.empty());
    ++observed_frames;
  });
  const auto observed_frame = rig.At(observed, 45);
  const auto reference_frame = rig.At(whole, 45);
  ASSERT_TRUE(observed_frame && reference_frame);
  EXPECT_EQ(observed_frame->depth.depth_mm, reference_frame->depth.depth_mm);
  EXPECT_EQ(observed_frames, 1);
}

// The frame timing's configuration problems, named as the struct's fields (the scenario file
// calls device_drift_ppm and device_clock_offset_s drift_ppm and clock_offset_s).
TEST(SimulatedSensorTest, TimingConfigProblemsNameTheField) {
  SensorTimingConfig timing;
  EXPECT_TRUE(timing.Problems().empty());
  timing.frame_period_ms = 1.0;  // the bounds
  timing.transfer_latency_ms = 1000.0;
  timing.device_drift_ppm = -1e5;
  EXPECT_TRUE(timing.Problems().empty());
  timing.frame_period_ms = 0.999;
  timing.frame_phase_ms = -1.0;
  timing.device_clock_offset_s = std::nan("");
  ASSERT_EQ(timing.Problems().size(), 3u);
  EXPECT_EQ(timing.Problems()[0].field, "frame_period_ms");
  EXPECT_EQ(timing.Problems()[1].field, "frame_phase_ms");
  EXPECT_EQ(timing.Problems()[2].field, "device_clock_offset_s");
}

}  // namespace
}  // namespace trigait::sim
