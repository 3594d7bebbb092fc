// Gait analysis (gait/gait_analysis.h) of the simulated walk's ground truth against what the
// walk is built from: the gait cycle cut from the clip and the script laid on the line.
#include <gtest/gtest.h>

#include <string>

#include "gait/gait_analysis.h"
#include "harness/simulation_run.h"
#include "sim/walk_motion.h"
#include "sim/world.h"

namespace trigait::harness {
namespace {

// paper_walk's true hips and ankles every 60 ms (the fusion cycle) for 60 s.
TEST(GaitTruthTest, TheWalksTruthGivesTheCycleAndTheScriptItIsBuiltFrom) {
  const Scenario scenario =
      LoadScenario(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/paper_walk.yaml");
  const auto world = BuildWorld(scenario);
  const sim::WalkMotion* walk = world->walk();
  ASSERT_NE(walk, nullptr);
  gait::GaitAccumulator accumulator;
  for (core::TimeNs t_ns = 0; t_ns < core::SecondsToNs(60.0); t_ns += 60'000'000) {
    gait::GaitSample sample;
    sample.time_s = core::NsToSeconds(t_ns);
    sample.hip_left_W_m = world->TruePointAt(core::JointId::kHipLeft, t_ns);
    sample.hip_right_W_m = world->TruePointAt(core::JointId::kHipRight, t_ns);
    sample.ankle_left_W_m = world->TruePointAt(core::JointId::kAnkleLeft, t_ns);
    sample.ankle_right_W_m = world->TruePointAt(core::JointId::kAnkleRight, t_ns);
    accumulator.Add(sample);
  }
  accumulator.Finish();
  const gait::GaitSummary summary = accumulator.summary();

  // The walk: two steps per gait cycle; each step as long as the script's steps on the line
  // (the clip's own, shortened to fit); the speed one stride per cycle.
  const double cycle_s = walk->cycle().duration_s;
  const double stride_m = 2.0 * walk->path_step_length_m();
  ASSERT_TRUE(summary.cadence_steps_per_min && summary.stride_length_m && summary.speed_m_s);
  // Bounds: cadence 0.5 % and speed 1 % (events from 60 ms samples, refined), the stride 1 cm.
  EXPECT_NEAR(*summary.cadence_steps_per_min, 120.0 / cycle_s, 0.005 * 120.0 / cycle_s);
  EXPECT_NEAR(*summary.stride_length_m, stride_m, 0.01);
  EXPECT_NEAR(*summary.speed_m_s, stride_m / cycle_s, 0.01 * stride_m / cycle_s);
  // A step (the feet's distance at a strike) lies between the script's step on the line and
  // the clip's own: paper_walk's line is too short for the clip's steps, so the walk travels
  // the script's while the legs keep the clip's motion (the stance foot slides, WalkConfig).
  EXPECT_GE(walk->cycle().step_length_m, walk->path_step_length_m());
  EXPECT_GT(*summary.step_length_m, walk->path_step_length_m() - 0.01);
  EXPECT_LT(*summary.step_length_m, walk->cycle().step_length_m + 0.01);
  // One pass per straight segment of the script in the 60 s; a turn between each two.
  const double period_s = walk->period_s();
  int straight_in_60_s = 0;
  for (double start_s = 0.0; start_s < 60.0; start_s += period_s) {
    for (const sim::WalkSegment& segment : walk->segments()) {
      if (!segment.turning && start_s + segment.end_s - 0.5 < 60.0) ++straight_in_60_s;
    }
  }
  EXPECT_GE(straight_in_60_s, 10);
  EXPECT_NEAR(static_cast<double>(summary.passes), straight_in_60_s, 1.0);
  EXPECT_EQ(summary.turns_excluded, summary.passes - 1);
  // A walk's stance is 55-70 % of its stride; both feet strike about as often.
  EXPECT_GT(*summary.stance_pct, 55.0);
  EXPECT_LT(*summary.stance_pct, 70.0);
  EXPECT_NEAR(static_cast<double>(summary.per_side[0].steps),
              static_cast<double>(summary.per_side[1].steps), 3.0);
}

}  // namespace
}  // namespace trigait::harness
