// Simulation speed: depth renders per second of one 512x424 view of the walking mannequin
// (OSMesa, CPU only), and the pieces around it. Run: build/sim_bench
#include <benchmark/benchmark.h>

#include <vector>

#include "core/clock.h"
#include "core/random.h"
#include "sim/depth_noise.h"
#include "sim/depth_renderer.h"
#include "sim/simulated_sensor.h"
#include "sim/world.h"

namespace {

using trigait::sim::World;

World& WalkWorld() {
  static World world{trigait::sim::SceneConfig{}};
  return world;
}

trigait::core::SensorPlacement Frontal() {
  trigait::core::SensorPlacement sensor;
  sensor.name = "k1";
  sensor.p_WC_m = {0.915, 0.0, 0.8};
  sensor.yaw_deg = 90.0;
  return sensor;
}

// Posing only (qpos + mj_kinematics).
void BM_SetTime(benchmark::State& state) {
  World& world = WalkWorld();
  trigait::core::TimeNs t = 0;
  for (auto _ : state) {
    world.SetTime(t += 33'333'333);
    benchmark::DoNotOptimize(world.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SetTime);

// One depth render of one view, a new pose every time.
void BM_RenderDepth(benchmark::State& state) {
  World& world = WalkWorld();
  trigait::sim::DepthRenderer renderer(world, 512, 424);
  std::vector<float> depth;
  const auto sensor = Frontal();
  trigait::core::TimeNs t = 0;
  for (auto _ : state) {
    world.SetTime(t += 33'333'333);
    renderer.Render(world, sensor, depth);
    benchmark::DoNotOptimize(depth.data());
  }
  state.counters["renders/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderDepth)->Unit(benchmark::kMillisecond)->UseRealTime();

// paper_walk's k1: 2.2 m high, looking 28 deg down toward the walking line (much floor in view).
trigait::core::SensorPlacement PaperWalkK1() {
  trigait::core::SensorPlacement sensor;
  sensor.name = "k1";
  sensor.p_WC_m = {0.0, 0.0, 2.2};
  sensor.yaw_deg = 48.01;
  sensor.pitch_deg = -28.0;
  return sensor;
}

// Kinect depth format + Fankhauser noise (with per-pixel incidence) of one rendered image:
// argument 0 the level frontal view, 1 paper_walk's tilted k1.
void BM_DepthNoise(benchmark::State& state) {
  World& world = WalkWorld();
  trigait::sim::DepthRenderer renderer(world, 512, 424);
  std::vector<float> depth;
  const auto sensor = state.range(0) == 0 ? Frontal() : PaperWalkK1();
  world.SetTime(1'000'000'000);
  renderer.Render(world, sensor, depth);
  trigait::core::Rng rng(1);
  trigait::core::DepthImage image;
  const auto rays = trigait::sim::PixelRays::Of(sensor.intrinsics);
  for (auto _ : state) {
    trigait::sim::MakeKinectDepth(depth, rays, trigait::sim::DepthNoiseConfig{}, rng, image);
    benchmark::DoNotOptimize(image.depth_mm.data());
  }
}
BENCHMARK(BM_DepthNoise)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// A whole simulated sensor frame (pose, render, noise, tracker), one new frame per iteration.
class SteppedClock : public trigait::core::Clock {
 public:
  trigait::core::TimeNs NowNs() const override { return now_ns; }
  trigait::core::TimeNs now_ns = 0;
};
void BM_SensorFrame(benchmark::State& state) {
  World& world = WalkWorld();
  trigait::sim::DepthRenderer renderer(world, 512, 424);
  SteppedClock clock;
  trigait::sim::SimulatedSensor sensor(world, renderer, Frontal(), {}, {}, {}, clock, clock, 1);
  for (auto _ : state) {
    clock.now_ns += 33'333'334;
    benchmark::DoNotOptimize(sensor.NewestFrameReceivedBy(clock.now_ns));
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SensorFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
