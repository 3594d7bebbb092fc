#include "sim/frame_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <memory>
#include <stdexcept>
#include <vector>

#include "sim/simulated_sensor.h"

namespace trigait::sim {
namespace {

class FakeClock : public core::Clock {
 public:
  core::TimeNs NowNs() const override { return now_ns; }
  core::TimeNs now_ns = 0;
};

// Jobs run on the workers, each in its own world (a world per worker, not the caller's), and
// on a thread that asks for one; a bad count or a scene that cannot be built is refused.
TEST(FramePoolTest, RunsJobsInTheWorkersOwnWorlds) {
  FramePool pool(SceneConfig{}, 64, 48, 2);
  EXPECT_EQ(pool.workers(), 2);
  std::vector<std::promise<const World*>> done(8);
  for (auto& promise : done) {
    pool.Submit([&promise](FrameWorkspace& workspace) { promise.set_value(&workspace.world); });
  }
  std::vector<const World*> worlds;
  for (auto& promise : done) worlds.push_back(promise.get_future().get());
  for (const World* world : worlds) {
    EXPECT_NE(world, nullptr);
    EXPECT_EQ(world->tracked_points().size(), 6u);
  }
  // Nothing waiting: the caller has nothing to help with.
  World own_world{SceneConfig{}};
  DepthRenderer own_renderer(own_world, 64, 48);
  FrameWorkspace own{own_world, own_renderer};
  EXPECT_FALSE(pool.RunOneHere(own));
  EXPECT_THROW(FramePool(SceneConfig{}, 64, 48, 0), std::invalid_argument);
  SceneConfig missing;
  missing.walk.clip_path = "motion/no_such_clip.bvh";
  FramePool failing(missing, 64, 48, 2);  // the workers start at the first job
  EXPECT_THROW(failing.Start(), std::runtime_error);
  EXPECT_THROW(failing.Submit([](FrameWorkspace&) {}), std::runtime_error);
}

// A sensor with a pool gives the frames it gives without one (made ahead on the workers, or
// by the asking thread helping), whole and windowed.
TEST(FramePoolTest, ASensorGivesTheSameFramesWithWorkers) {
  World world{SceneConfig{}};
  DepthRenderer renderer(world, 512, 424);
  FramePool pool(SceneConfig{}, 512, 424, 1);
  FakeClock true_clock, host_clock;
  core::SensorPlacement placement;
  placement.name = "k1";
  placement.p_WC_m = {0.0, 0.0, 2.2};
  placement.yaw_deg = 48.0;
  placement.pitch_deg = -28.0;
  for (const auto kind : {core::DepthDemand::Kind::kAll, core::DepthDemand::Kind::kAroundJoints}) {
    SimulatedSensor alone(world, renderer, placement, SensorTimingConfig{}, DepthNoiseConfig{},
                          TrackerConfig{}, true_clock, host_clock, 9,
                          TrackerErrorModel(TrackerErrorConfig{}, 1, 9));
    SimulatedSensor helped(world, renderer, placement, SensorTimingConfig{}, DepthNoiseConfig{},
                           TrackerConfig{}, true_clock, host_clock, 9,
                           TrackerErrorModel(TrackerErrorConfig{}, 1, 9));
    alone.SetDepthDemand({kind, 20});
    helped.SetDepthDemand({kind, 20});
    helped.SetFramePool(&pool);
    // Queries every 60 ms, as a client's cycle.
    for (int cycle = 10; cycle < 40; ++cycle) {
      true_clock.now_ns = host_clock.now_ns = cycle * 60 * core::kNsPerMs;
      const auto a = alone.NewestFrameReceivedBy(host_clock.now_ns);
      const auto b = helped.NewestFrameReceivedBy(host_clock.now_ns);
      ASSERT_TRUE(a && b);
      EXPECT_EQ(a->sequence, b->sequence);
      EXPECT_EQ(a->depth.depth_mm, b->depth.depth_mm) << cycle;
      ASSERT_EQ(a->joints.size(), b->joints.size());
      for (std::size_t j = 0; j < a->joints.size(); ++j) {
        EXPECT_EQ(a->joints[j].p_CJ_m.x, b->joints[j].p_CJ_m.x);
        EXPECT_EQ(a->joints[j].state, b->joints[j].state);
      }
    }
    EXPECT_EQ(alone.frames_rendered(), helped.frames_rendered());
  }
}

}  // namespace
}  // namespace trigait::sim
