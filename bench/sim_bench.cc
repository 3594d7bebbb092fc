// Simulation speed: depth renders per second of one 512x424 view of the walking mannequin
// (OSMesa, CPU only), and the pieces around it. Run: build/sim_bench
#include <GL/osmesa.h>
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <cstdint>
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

// The stock baseline every speed figure is given beside (the brief, issue 8): MuJoCo's own
// off-screen path on OSMesa, mjv_updateScene + mjr_render (lit, coloured, every geom) +
// mjr_readPixels of the colour and the depth, 512 x 424, offscreen multisampling off, the same
// walking world and pose sequence as BM_RenderDepth, a free camera where Frontal() stands
// looking the same way. Its real-time factor is images/s / 90 (three sensors at 30 Hz).
// Machines of this kind differ about 2x in speed between sessions: a speed figure means
// something only as a ratio to this one, measured in the same session. Run it alone
// (--benchmark_filter=Stock): DepthRenderer sets LP_NUM_THREADS=0 for the whole process, and
// Mesa reads it once, so after another benchmark the stock path would run single-threaded.
void BM_StockMujocoRender(benchmark::State& state) {
  World& world = WalkWorld();
  constexpr int kWidth = 512, kHeight = 424;
  // An OSMesa context of its own (the offscreen framebuffer mjr_makeContext makes is the
  // model's offwidth x offheight, 640 x 480 by default: large enough).
  std::vector<std::uint32_t> window(640 * 480);
  OSMesaContext context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (context == nullptr ||
      !OSMesaMakeCurrent(context, window.data(), GL_UNSIGNED_BYTE, 640, 480)) {
    state.SkipWithError("no OSMesa context");
    return;
  }
  mjvScene scene;
  mjvOption option;
  mjvCamera camera;
  mjrContext render_context;
  mjv_defaultScene(&scene);
  mjv_defaultOption(&option);
  mjv_defaultCamera(&camera);
  mjr_defaultContext(&render_context);
  // A copy of the model with offscreen multisampling off (MuJoCo's default is 4 samples).
  mjModel* model = mj_copyModel(nullptr, world.model());
  model->vis.quality.offsamples = 0;
  mjv_makeScene(model, &scene, 2000);
  mjr_makeContext(model, &render_context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &render_context);
  // Frontal(): at (0.915, 0, 0.8) looking along +y; the free camera looks at a point 2 m ahead.
  camera.type = mjCAMERA_FREE;
  camera.lookat[0] = 0.915;
  camera.lookat[1] = 2.0;
  camera.lookat[2] = 0.8;
  camera.distance = 2.0;
  camera.azimuth = 90.0;
  camera.elevation = 0.0;
  const mjrRect viewport = {0, 0, kWidth, kHeight};
  std::vector<unsigned char> rgb(3 * kWidth * kHeight);
  std::vector<float> depth(kWidth * kHeight);
  trigait::core::TimeNs t = 0;
  for (auto _ : state) {
    world.SetTime(t += 33'333'333);
    mjv_updateScene(model, world.data(), &option, nullptr, &camera, mjCAT_ALL, &scene);
    mjr_render(viewport, &scene, &render_context);
    mjr_readPixels(rgb.data(), depth.data(), viewport, &render_context);
    benchmark::DoNotOptimize(depth.data());
  }
  state.counters["renders/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["realtime_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()) / 90.0, benchmark::Counter::kIsRate);
  mjr_freeContext(&render_context);
  mjv_freeScene(&scene);
  mj_deleteModel(model);
  OSMesaDestroyContext(context);
}
BENCHMARK(BM_StockMujocoRender)->Unit(benchmark::kMillisecond)->UseRealTime();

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
// argument 0 the level frontal view, 1 paper_walk's tilted k1; second argument 0 the axial
// noise alone, 1 the defaults (with flying pixels and libfreenect2's edge filter), 2 flying
// pixels without the filter.
void BM_DepthNoise(benchmark::State& state) {
  World& world = WalkWorld();
  trigait::sim::DepthRenderer renderer(world, 512, 424);
  std::vector<float> depth;
  const auto sensor = state.range(0) == 0 ? Frontal() : PaperWalkK1();
  world.SetTime(1'000'000'000);
  renderer.Render(world, sensor, depth);
  const trigait::core::CounterRng draws(1, "bench depth frames");
  std::uint64_t frame = 0;
  trigait::core::DepthImage image;
  const auto rays = trigait::sim::PixelRays::Of(sensor.intrinsics);
  trigait::sim::DepthNoiseConfig config;
  if (state.range(1) == 0) {
    config.flying_pixels.enabled = false;
    config.edge_filter.enabled = false;
  }
  if (state.range(1) == 2) config.edge_filter.enabled = false;
  for (auto _ : state) {
    trigait::sim::MakeKinectDepth(depth, rays, config, draws.ForItem(frame++), image);
    benchmark::DoNotOptimize(image.depth_mm.data());
  }
}
BENCHMARK(BM_DepthNoise)
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond);

// A whole simulated sensor frame (pose, render, noise, tracker), one new frame per iteration.
class SteppedClock : public trigait::core::Clock {
 public:
  trigait::core::TimeNs NowNs() const override { return now_ns; }
  trigait::core::TimeNs now_ns = 0;
};
// Argument: what the client reads (DepthDemand): 0 every pixel, 1 the rig's 20 x 20 patches
// around the joints (the default client), 2 none (with the ideal tracker: the render-free mode).
void BM_SensorFrame(benchmark::State& state) {
  World& world = WalkWorld();
  trigait::sim::DepthRenderer renderer(world, 512, 424);
  SteppedClock clock;
  trigait::sim::TrackerConfig tracker;
  if (state.range(0) == 2) tracker.mode = trigait::sim::TrackerConfig::Mode::kIdeal;
  trigait::sim::SimulatedSensor sensor(world, renderer, PaperWalkK1(), {}, {}, tracker, clock,
                                       clock, 1);
  using Kind = trigait::core::DepthDemand::Kind;
  const Kind kinds[] = {Kind::kAll, Kind::kAroundJoints, Kind::kNone};
  sensor.SetDepthDemand({kinds[state.range(0)], 20});
  clock.now_ns = 1'000'000'000;  // the subject in view
  for (auto _ : state) {
    clock.now_ns += 33'333'334;
    benchmark::DoNotOptimize(sensor.NewestFrameReceivedBy(clock.now_ns));
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SensorFrame)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

// A sensor's pixel rays through the factory lens (made once per sensor, at its first frame
// with pixels).
void BM_PixelRays(benchmark::State& state) {
  const auto sensor = PaperWalkK1();
  for (auto _ : state) {
    benchmark::DoNotOptimize(trigait::sim::PixelRays::Of(sensor.intrinsics).x_over_z.data());
  }
}
BENCHMARK(BM_PixelRays)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
