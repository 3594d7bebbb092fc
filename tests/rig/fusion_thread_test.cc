#include "rig/os/fusion_thread.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "core/random.h"
#include "rig/rig_server.h"
#include "tests/rig/rig_fakes.h"

namespace trigait::rig {
namespace {

using core::kNsPerMs;

// A cycle's measurements: every sensor's noisy reading of the known joints walking along x,
// some not tracked or inferred, some with the tracker's depth (so every method runs, and some
// fail: a noisy range can miss the other spheres).
std::map<int, MeasurementMessage> NoisyCycle(const RigGeometry& geometry, std::int64_t cycle,
                                             core::Rng& rng) {
  std::map<int, MeasurementMessage> inputs;
  for (int sensor = 0; sensor < static_cast<int>(geometry.sensors.size()); ++sensor) {
    if (rng.Bernoulli(0.05)) continue;  // a lost datagram
    MeasurementMessage m;
    m.sensor_index = static_cast<std::uint16_t>(sensor);
    m.cycle = cycle;
    // Up to 30 ms before the cycle's capture instant (the default schedule: 60 ms cycles).
    m.capture_time_ns = Schedule(ScheduleConfig{}, 3).CaptureInstant(cycle) -
                        static_cast<core::TimeNs>(rng.Uniform(0, 3e7));
    m.send_time_ns = m.capture_time_ns;
    for (const auto& [joint, p] : testing::KnownJoints()) {
      const core::Vec3 p_W{p.x + 0.01 * static_cast<double>(cycle), p.y, p.z};
      const core::Vec3 p_C =
          core::WorldToCamera(geometry.sensors[static_cast<std::size_t>(sensor)], p_W);
      WireJoint w;
      w.joint = joint;
      const double state = rng.Uniform01();
      w.state = state < 0.1   ? core::TrackingState::kNotTracked
                : state < 0.2 ? core::TrackingState::kInferred
                              : core::TrackingState::kTracked;
      w.depth_m = p_C.z + rng.Normal(0.0, 0.02);
      w.theta1_rad = std::atan(p_C.x / p_C.z) + rng.Normal(0.0, 0.005);
      w.theta2_rad = std::atan(-p_C.y / p_C.z) + rng.Normal(0.0, 0.005);
      w.tracker_depth_m = rng.Bernoulli(0.8) ? p_C.z + rng.Normal(0.0, 0.01) : 0.0;
      m.joints.push_back(w);
    }
    inputs.emplace(sensor, std::move(m));
  }
  return inputs;
}

std::unique_ptr<CycleFusion> MakeFusion(const RigGeometry& geometry) {
  return std::make_unique<CycleFusion>(geometry, MultiviewModel{}, fusion::TrackingFilterConfig{});
}

void ExpectSameEstimates(const std::vector<FusedEstimate>& expected,
                         const std::vector<FusedEstimate>& actual) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(actual[i].cycle, expected[i].cycle) << i;
    EXPECT_EQ(actual[i].joint, expected[i].joint) << i;
    EXPECT_EQ(actual[i].method, expected[i].method) << i;
    EXPECT_EQ(actual[i].time_ns, expected[i].time_ns) << i;
    // To the bit: the same code on the same inputs in the same order.
    EXPECT_EQ(actual[i].p_W_m.x, expected[i].p_W_m.x) << i;
    EXPECT_EQ(actual[i].p_W_m.y, expected[i].p_W_m.y) << i;
    EXPECT_EQ(actual[i].p_W_m.z, expected[i].p_W_m.z) << i;
  }
}

// 600 cycles through the thread, the estimates taken at random moments (and with some left in
// the caller's vector), give InlineFusion's estimates to the bit, in order, with its counts and
// failures; for a queue of one cycle woken at each (Submit blocks at every cycle) and for the
// defaults.
TEST(FusionThreadTest, GivesTheInlineFusionsEstimatesInOrder) {
  const RigGeometry geometry = testing::PaperLikeGeometry();
  for (const auto& [max_queued, wake_after] :
       {std::pair<std::size_t, std::size_t>{1, 1}, {256, 64}}) {
    InlineFusion inline_fusion(MakeFusion(geometry));
    os::FusionThread thread(MakeFusion(geometry), max_queued, wake_after);
    core::Rng inputs_rng(7);
    core::Rng take_rng(11);
    std::vector<FusedEstimate> expected;
    std::vector<FusedEstimate> taken;
    for (std::int64_t cycle = 1; cycle <= 600; ++cycle) {
      const std::map<int, MeasurementMessage> inputs = NoisyCycle(geometry, cycle, inputs_rng);
      inline_fusion.Submit(cycle, inputs);
      inline_fusion.TakeEstimates(expected);
      thread.Submit(cycle, inputs);
      if (take_rng.Bernoulli(0.3)) thread.TakeEstimates(taken);
    }
    thread.Wait();
    thread.TakeEstimates(taken);
    ExpectSameEstimates(expected, taken);
    EXPECT_GT(expected.size(), 600u * 30u);
    const FusionCounts a = inline_fusion.counts();
    const FusionCounts b = thread.counts();
    EXPECT_EQ(b.cycles_fused, 600u);
    EXPECT_EQ(b.cycles_fused, a.cycles_fused);
    EXPECT_EQ(b.estimates, a.estimates);
    EXPECT_EQ(b.trilaterations, a.trilaterations);
    EXPECT_EQ(b.fusion_failures, a.fusion_failures);
    EXPECT_GT(a.fusion_failures, 0u);  // the noise makes some: their counting is compared too
    EXPECT_EQ(thread.fusion().failure_counts(), inline_fusion.fusion().failure_counts());
  }
}

// Destroyed with cycles still queued and estimates not taken: it finishes them and stops
// (no hang, nothing touched after), and one that never got work stops too.
TEST(FusionThreadTest, StopsWithWorkQueuedOrNone) {
  const RigGeometry geometry = testing::PaperLikeGeometry();
  core::Rng rng(3);
  {
    os::FusionThread thread(MakeFusion(geometry), 8, 8);
    for (std::int64_t cycle = 1; cycle <= 20; ++cycle) {
      thread.Submit(cycle, NoisyCycle(geometry, cycle, rng));
    }
  }
  { os::FusionThread idle(MakeFusion(geometry)); }
  SUCCEED();
}

// A server fusing through a FusionThread hands on_estimate the estimates of one fusing inline,
// in the same order, once flushed (none before its first fusion time; Stop flushes), and counts
// the same.
TEST(FusionThreadTest, AServerWithItFusesAsOneWithout) {
  struct Server {
    testing::FakeWorld world;
    testing::FakeClock clock{world};
    testing::FakeLoop loop{world, clock};
    testing::FakeNetwork network{world};
    testing::FakeTransport transport{network, {"server", 9000}, clock};
    testing::FakeTransport peer{network, {"peer", 1}, clock};
    std::unique_ptr<RigServer> server;
    std::vector<FusedEstimate> estimates;
    explicit Server(const FusionRunnerFactory& runner) {
      ServerConfig config;
      config.listen = {"server", 9000};
      config.geometry = testing::PaperLikeGeometry();
      server = std::make_unique<RigServer>(config, loop, transport, runner);
      server->on_estimate = [this](const FusedEstimate& e) { estimates.push_back(e); };
      server->Start();
    }
  };
  Server inline_server(nullptr);
  Server threaded_server([](std::unique_ptr<CycleFusion> fusion) {
    return std::make_unique<os::FusionThread>(std::move(fusion));
  });
  core::Rng rng(5);
  const RigGeometry geometry = testing::PaperLikeGeometry();
  const Schedule& schedule = inline_server.server->schedule();
  for (std::int64_t cycle = 1; cycle <= 100; ++cycle) {
    const std::map<int, MeasurementMessage> inputs = NoisyCycle(geometry, cycle, rng);
    for (Server* s : {&inline_server, &threaded_server}) {
      // The cycle's measurements arrive in it, then its fusion time passes.
      s->world.RunUntil(schedule.CycleStart(cycle) + 1 * kNsPerMs);
      for (const auto& [sensor, message] : inputs)
        s->peer.SendTo({"server", 9000}, Encode(message));
      s->world.RunUntil(schedule.FusionTime(cycle) + 1 * kNsPerMs);
    }
  }
  threaded_server.server->Stop();
  inline_server.server->Stop();
  ExpectSameEstimates(inline_server.estimates, threaded_server.estimates);
  EXPECT_GT(inline_server.estimates.size(), 100u * 30u);
  EXPECT_EQ(threaded_server.server->stats().estimates, inline_server.server->stats().estimates);
  EXPECT_EQ(threaded_server.server->stats().cycles_fused,
            inline_server.server->stats().cycles_fused);
  EXPECT_EQ(threaded_server.server->failure_counts(), inline_server.server->failure_counts());
}

}  // namespace
}  // namespace trigait::rig
