#include "gait/gait_analysis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace trigait::gait {
namespace {

using core::Vec3;
constexpr double kPi = std::numbers::pi;

// A synthetic walk along +x and back: passes of `pass_s` with `turn_s` between them (no
// samples then: the tracks lost while turning). The pelvis moves at `speed_m_s`; each ankle
// stands still in the world for the stance (`stance_share` of the stride: its position ahead
// of the pelvis falls linearly from +a to -a) and swings forward for the rest (rises back to
// +a); the right foot half a stride after the left, the ankles `width_m` apart. So a heel
// strike is where the foot is furthest ahead (stride phase 0), its toe-off furthest behind
// (phase stance_share), a step is half a stride long: speed * stride_s / 2.
struct SyntheticWalk {
  double stride_s = 1.2;
  double speed_m_s = 1.0;
  double stance_share = 0.62;
  double width_m = 0.12;
  double pass_s = 6.0;
  double turn_s = 1.0;
  int passes = 4;
  double dt_s = 0.06;
  double noise_m = 0.0;

  // The foot ahead of the pelvis at stride phase `phase` (0-1).
  double Ahead(double phase) const {
    const double a = speed_m_s * stance_share * stride_s / 2.0;
    if (phase < stance_share) return a - 2.0 * a * phase / stance_share;
    return -a + 2.0 * a * (phase - stance_share) / (1.0 - stance_share);
  }

  std::vector<GaitSample> Samples(unsigned seed = 1) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, noise_m);
    const auto jitter = [&] {
      return noise_m > 0 ? Vec3{noise(rng), noise(rng), noise(rng)} : Vec3{};
    };
    std::vector<GaitSample> samples;
    const double period_s = pass_s + turn_s;
    for (double t = 0.0; t < passes * period_s; t += dt_s) {
      const int pass = static_cast<int>(t / period_s);
      const double in_pass_s = t - pass * period_s;
      if (in_pass_s > pass_s) continue;  // turning
      const double direction = pass % 2 == 0 ? 1.0 : -1.0;
      const double start_x = pass % 2 == 0 ? 0.0 : speed_m_s * pass_s;
      const double x = start_x + direction * speed_m_s * in_pass_s;
      const Vec3 pelvis{x, 0.0, 0.9};
      const double left_phase = std::fmod(t / stride_s, 1.0);
      const double right_phase = std::fmod(t / stride_s + 0.5, 1.0);
      GaitSample s;
      s.time_s = t;
      s.hip_left_W_m = pelvis + Vec3{0.0, 0.1, 0.0} + jitter();
      s.hip_right_W_m = pelvis + Vec3{0.0, -0.1, 0.0} + jitter();
      s.ankle_left_W_m = Vec3{x + direction * Ahead(left_phase), 0.5 * width_m, 0.1} + jitter();
      s.ankle_right_W_m = Vec3{x + direction * Ahead(right_phase), -0.5 * width_m, 0.1} + jitter();
      samples.push_back(s);
    }
    return samples;
  }
};

TEST(GaitAnalysisTest, FindsEachPassAndEachFootsEventsAtTheirTimes) {
  const SyntheticWalk walk;
  const auto passes = AnalyzePasses(walk.Samples());
  ASSERT_EQ(passes.size(), 4u);
  for (std::size_t p = 0; p < passes.size(); ++p) {
    const PassAnalysis& pass = passes[p];
    EXPECT_NEAR(std::abs(pass.direction_W.x), 1.0, 1e-6);
    EXPECT_EQ(pass.direction_W.x > 0, p % 2 == 0);
    // Left heel strikes at t = k T (right: half a stride later), toe-offs stance_share T after.
    // Bound: 25 ms (samples 60 ms apart; the parabola refines a sharp extreme to within this).
    for (const GaitEvent& e : pass.events) {
      double phase_s = e.time_s;
      if (e.side == Side::kRight) phase_s -= walk.stride_s / 2.0;
      if (!e.heel_strike) phase_s -= walk.stance_share * walk.stride_s;
      const double off_s = phase_s - walk.stride_s * std::round(phase_s / walk.stride_s);
      EXPECT_LT(std::abs(off_s), 0.025) << "pass " << p << " at " << e.time_s;
    }
    EXPECT_GE(pass.events.size(), 16u);  // 5 strides a pass, 4 events each, less the edges
  }
}

TEST(GaitAnalysisTest, TheParametersOfAKnownWalk) {
  const SyntheticWalk walk;
  GaitAccumulator accumulator;
  for (const GaitSample& s : walk.Samples()) accumulator.Add(s);
  accumulator.Finish();
  const GaitSummary summary = accumulator.summary();
  EXPECT_EQ(summary.passes, 4);
  EXPECT_EQ(summary.turns_excluded, 3);
  EXPECT_NEAR(summary.excluded_s, 3 * walk.turn_s, 0.2);
  // Two steps a stride: 100 steps/min at a 1.2 s stride; a stride is 1.2 m at 1 m/s, the step
  // half of it; the width as built; the stance as built (bound 2.5 points: its toe-off is a
  // sharp corner sampled every 60 ms, which the parabola places within 30 ms, 2.5 % of a stride).
  ASSERT_TRUE(summary.cadence_steps_per_min && summary.stride_length_m && summary.speed_m_s);
  EXPECT_NEAR(*summary.cadence_steps_per_min, 100.0, 0.5);
  EXPECT_NEAR(*summary.stride_length_m, 1.2, 0.01);
  EXPECT_NEAR(*summary.step_length_m, 0.6, 0.01);
  EXPECT_NEAR(*summary.step_width_m, walk.width_m, 0.002);
  EXPECT_NEAR(*summary.speed_m_s, 1.0, 0.01);
  EXPECT_NEAR(*summary.stance_pct, 62.0, 2.5);
  EXPECT_NEAR(*summary.swing_pct, 38.0, 2.5);
  for (const SideSummary& side : summary.per_side) {
    EXPECT_GT(side.steps, 8);
    EXPECT_NEAR(*side.stride_length_m, 1.2, 0.01);
  }
}

// Bound: with 30 mm of noise on every joint (a fused track's size), cadence within 1 %, step
// and stride lengths within 2 cm, speed within 2 % (averaged over 20 strides).
TEST(GaitAnalysisTest, NoiseOnTheTracksMovesTheParametersLittle) {
  SyntheticWalk walk;
  walk.noise_m = 0.03;
  GaitAccumulator accumulator;
  for (const GaitSample& s : walk.Samples(7)) accumulator.Add(s);
  accumulator.Finish();
  const GaitSummary summary = accumulator.summary();
  ASSERT_TRUE(summary.cadence_steps_per_min && summary.step_length_m && summary.speed_m_s);
  EXPECT_NEAR(*summary.cadence_steps_per_min, 100.0, 1.0);
  EXPECT_NEAR(*summary.step_length_m, 0.6, 0.02);
  EXPECT_NEAR(*summary.stride_length_m, 1.2, 0.02);
  EXPECT_NEAR(*summary.speed_m_s, 1.0, 0.02);
}

TEST(GaitAnalysisTest, StandingStillIsNoPassAndBadSamplesAreSkipped) {
  std::vector<GaitSample> samples;
  for (int k = 0; k < 200; ++k) {
    GaitSample s;
    s.time_s = 0.06 * k;
    s.ankle_left_W_m = {0.1 * std::sin(k * 0.3), 0.1, 0.1};
    s.ankle_right_W_m = {0.0, -0.1, 0.1};
    samples.push_back(s);
  }
  samples[50].ankle_left_W_m.x = std::nan("");
  samples[60].time_s = samples[59].time_s;  // not later: skipped
  EXPECT_TRUE(AnalyzePasses(samples).empty());
  GaitAccumulator accumulator;
  for (const GaitSample& s : samples) accumulator.Add(s);
  accumulator.Finish();
  const GaitSummary summary = accumulator.summary();
  EXPECT_EQ(summary.passes, 0);
  EXPECT_FALSE(summary.cadence_steps_per_min.has_value());
  EXPECT_FALSE(summary.speed_m_s.has_value());
}

// A long session is analysed pass by pass as it streams (the same figures as all at once) and
// keeps one pass's samples at a time.
TEST(GaitAnalysisTest, AStreamedSessionGivesTheFiguresOfTheWhole) {
  SyntheticWalk walk;
  walk.passes = 40;  // 280 s
  const auto samples = walk.Samples();
  GaitAccumulator accumulator;
  for (const GaitSample& s : samples) accumulator.Add(s);
  accumulator.Finish();
  const GaitSummary streamed = accumulator.summary();
  const auto passes = AnalyzePasses(samples);
  EXPECT_EQ(streamed.passes, static_cast<std::int64_t>(passes.size()));
  EXPECT_EQ(streamed.passes, 40);
  std::int64_t strides = 0;
  for (const PassAnalysis& pass : passes) strides += static_cast<std::int64_t>(pass.strides.size());
  EXPECT_EQ(streamed.strides, strides);
  EXPECT_NEAR(*streamed.cadence_steps_per_min, 100.0, 0.5);
}

}  // namespace
}  // namespace trigait::gait
