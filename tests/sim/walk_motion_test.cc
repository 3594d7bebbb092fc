#include "sim/walk_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/data_paths.h"

namespace trigait::sim {
namespace {

const BvhClip& Clip() {
  static const BvhClip clip = [] {
    BvhClip c = LoadBvh(DataPath("motion/cmu/07_04.bvh"));
    RemoveSingleFrameSpikes(c);
    return c;
  }();
  return clip;
}

const Mannequin& Body() {
  static const Mannequin mannequin(Clip(), 1.76);
  return mannequin;
}

// The cycle: one stride of the slow walk, 1.2-1.7 s, its start and end poses within a few deg.
TEST(WalkMotionTest, FindsOneGaitCycle) {
  const WalkMotion walk(Clip(), Body(), WalkConfig{});
  EXPECT_GT(walk.cycle().duration_s, 1.2);
  EXPECT_LT(walk.cycle().duration_s, 1.7);
  EXPECT_LT(walk.cycle().match_error_deg, 3.0);
  // SOURCES.md: ~0.9 m/s for 07_04, here times the body scale (1.76 / 1.65).
  EXPECT_NEAR(walk.cycle().speed_m_per_s, 0.9 * 1.76 / 1.65, 0.1);
  // The step is half the root's travel in the clip over the cycle's frames (07_04's root
  // channels start Xposition Yposition Zposition; y is up), body-scaled.
  const auto& first = Clip().frames[static_cast<std::size_t>(walk.cycle().first_frame)];
  const auto& last =
      Clip().frames[static_cast<std::size_t>(walk.cycle().first_frame + walk.cycle().frame_count)];
  const double stride_units = std::hypot(last[0] - first[0], last[2] - first[2]);
  EXPECT_NEAR(walk.cycle().step_length_m, 0.5 * stride_units * Body().body_scale_m_per_unit(),
              1e-12);
}

// Without repeat: the script exactly, turns between direction changes, then standing at the end.
TEST(WalkMotionTest, ScheduleWithoutRepeat) {
  WalkConfig config;
  config.repeat_script = false;
  config.turn_duration_s = 0.8;
  const WalkMotion walk(Clip(), Body(), config);
  const auto& segments = walk.segments();
  ASSERT_EQ(segments.size(), 9u);  // 5 walks + 4 turns
  const double step_s = 0.5 * walk.cycle().duration_s;
  const double step_m = walk.cycle().step_length_m;
  const int steps[] = {3, -4, 4, -5, 3};
  for (int i = 0; i < 5; ++i) {
    const WalkSegment& s = segments[static_cast<std::size_t>(2 * i)];
    EXPECT_FALSE(s.turning);
    EXPECT_NEAR(s.end_s - s.start_s, std::abs(steps[i]) * step_s, 1e-9);
    EXPECT_NEAR(s.s_end_m - s.s_start_m, steps[i] * step_m, 1e-9);
    if (i < 4) {
      const WalkSegment& turn = segments[static_cast<std::size_t>(2 * i + 1)];
      EXPECT_TRUE(turn.turning);
      EXPECT_NEAR(turn.end_s - turn.start_s, 0.8, 1e-12);
    }
  }
  // The range (positions -2..3 steps) is centred on the 4 m line.
  EXPECT_NEAR(segments[0].s_start_m, 2.0 - 2.5 * step_m + 2 * step_m, 1e-9);
  // After the end: stays at the last position; heading turns by pi over a turn.
  EXPECT_NEAR(walk.PathAt(walk.period_s() + 5.0).s_m, segments.back().s_end_m, 1e-9);
  const auto before = walk.PathAt(segments[1].start_s);
  const auto after = walk.PathAt(segments[1].end_s);
  EXPECT_NEAR(after.heading_rad - before.heading_rad, std::numbers::pi, 1e-9);
  EXPECT_NEAR(after.s_m, before.s_m, 1e-9);
}

// A script that returns to its start needs no mirrored pass.
TEST(WalkMotionTest, BalancedScriptRepeatsAsIs) {
  WalkConfig config;
  config.script_steps = {2, -2};
  const WalkMotion walk(Clip(), Body(), config);
  EXPECT_EQ(walk.segments().size(), 4u);  // walk, turn, walk, turn
  EXPECT_NEAR(walk.PathAt(0.1).s_m, walk.PathAt(0.1 + walk.period_s()).s_m, 1e-9);
}

TEST(WalkMotionTest, PoseIsFiniteAndNormalised) {
  const WalkMotion walk(Clip(), Body(), WalkConfig{});
  for (core::TimeNs t = -core::kNsPerS; t < 30 * core::kNsPerS; t += 97 * core::kNsPerMs) {
    const MannequinPose pose = walk.PoseAt(t);
    EXPECT_TRUE(pose.p_W_root_m.IsFinite());
    const auto& q = pose.q_W_root;
    EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-9);
  }
}

TEST(WalkMotionTest, RejectsBadConfig) {
  WalkConfig config;
  config.turn_duration_s = -1.0;
  EXPECT_THROW(WalkMotion(Clip(), Body(), config), std::invalid_argument);
  config = WalkConfig{};
  config.line_end_m = config.line_start_m;
  EXPECT_THROW(WalkMotion(Clip(), Body(), config), std::invalid_argument);
  config = WalkConfig{};
  config.start_offset_s = std::nan("");
  EXPECT_THROW(WalkMotion(Clip(), Body(), config), std::invalid_argument);
}

// The walk's configuration problems (those that need no clip: whether the script fits on the
// line depends on the clip's step length, which WalkMotion checks).
TEST(WalkMotionTest, ConfigProblemsNameTheField) {
  WalkConfig walk;
  EXPECT_TRUE(walk.Problems().empty());
  walk.subject_height_m = 2.6;
  walk.line_end_m = walk.line_start_m;
  walk.script_steps = {3, 0};
  walk.turn_duration_s = 61.0;
  const core::ConfigProblems problems = walk.Problems();
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_EQ(problems[0].field, "subject_height_m");
  EXPECT_EQ(problems[1].field, "line_end_m");
  EXPECT_EQ(problems[2].field, "script_steps");
  EXPECT_EQ(problems[2].message, "a step count must be non-zero and within +/-1000, got 0");
  EXPECT_EQ(problems[3].field, "turn_duration_s");
  walk = {};
  walk.clip_path.clear();
  walk.script_steps.clear();
  ASSERT_EQ(walk.Problems().size(), 2u);
  EXPECT_EQ(walk.Problems()[0].field, "clip");
}

}  // namespace
}  // namespace trigait::sim
