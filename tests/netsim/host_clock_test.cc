#include "netsim/host_clock.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "netsim/simulator.h"

namespace trigait::netsim {
namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::TimeNs;

TEST(HostClockTest, OffsetAndDriftFollowTheLinearModel) {
  Simulator simulator;
  const HostClock clock(simulator, ClockConfig{.offset_ms = 500.0, .drift_ppm = 100.0});
  // host = 0.5 s + (1 + 100e-6) * true.
  EXPECT_EQ(clock.TrueToHost(0), 500 * kNsPerMs);
  EXPECT_EQ(clock.TrueToHost(10 * kNsPerS), 500 * kNsPerMs + 10 * kNsPerS + 1 * kNsPerMs);
  EXPECT_EQ(clock.TrueToHost(-kNsPerS), 500 * kNsPerMs - kNsPerS - 100'000);
  // NowNs reads the simulator's true time through it.
  simulator.RunUntil(2 * kNsPerS);
  EXPECT_EQ(clock.NowNs(), 500 * kNsPerMs + 2 * kNsPerS + 200'000);
}

TEST(HostClockTest, NegativeDriftRunsSlow) {
  Simulator simulator;
  const HostClock clock(simulator, ClockConfig{.offset_ms = -3.0, .drift_ppm = -78.0});
  EXPECT_EQ(clock.TrueToHost(kNsPerS), kNsPerS - 3 * kNsPerMs - 78'000);
}

TEST(HostClockTest, HostToTrueIsTheFirstTrueTimeReachingTheHostTime) {
  Simulator simulator;
  for (const double drift_ppm : {0.0, 37.3, -99.9, 1234.5, -5000.0}) {
    const HostClock clock(simulator, ClockConfig{.offset_ms = 12.345678, .drift_ppm = drift_ppm});
    // Host times across a wide range, including ones no true ns maps onto exactly.
    for (TimeNs host = -3 * kNsPerS; host < 100 * kNsPerS; host += 7'777'777'777 / 7 + 13) {
      const TimeNs t = clock.HostToTrue(host);
      EXPECT_GE(clock.TrueToHost(t), host) << "early at drift " << drift_ppm;
      EXPECT_LT(clock.TrueToHost(t - 1), host) << "not the first at drift " << drift_ppm;
    }
    // Round trip true -> host -> true is exact where the clock runs fast or at rate (every
    // host value is hit by at most one true ns).
    if (drift_ppm >= 0.0) {
      for (TimeNs t = 0; t < 50 * kNsPerS; t += 999'999'937) {
        EXPECT_EQ(clock.HostToTrue(clock.TrueToHost(t)), t);
      }
    }
  }
}

TEST(HostClockTest, ExtremeTimesAreClampedNotOverflowed) {
  Simulator simulator;
  const HostClock clock(simulator, ClockConfig{.offset_ms = 1.0, .drift_ppm = 50.0});
  EXPECT_EQ(clock.HostToTrue(std::numeric_limits<TimeNs>::max()), HostClock::kTimeLimitNs);
  EXPECT_EQ(clock.HostToTrue(std::numeric_limits<TimeNs>::min()), -HostClock::kTimeLimitNs);
  EXPECT_EQ(clock.FirstTrueTimeReading(std::numeric_limits<TimeNs>::max()),
            HostClock::kTimeLimitNs);
  // True times beyond the limit are clamped to it before the model: offset 1 ms + 1e18 ns +
  // 50 ppm of 1e18 ns (5e13 ns), exactly.
  EXPECT_EQ(clock.TrueToHost(std::numeric_limits<TimeNs>::max()),
            HostClock::kTimeLimitNs + 50'000'000'000'000 + kNsPerMs);
  EXPECT_EQ(clock.TrueToHost(std::numeric_limits<TimeNs>::min()),
            -HostClock::kTimeLimitNs - 50'000'000'000'000 + kNsPerMs);
}

TEST(HostClockTest, GranularityFloorsReads) {
  Simulator simulator;
  // 15.625 ms reads (GetSystemTimeAsFileTime-like), host = true + 1 ms.
  const HostClock clock(simulator, ClockConfig{.offset_ms = 1.0, .read_granularity_us = 15'625.0});
  EXPECT_EQ(clock.read_granularity_ns(), 15'625'000);
  EXPECT_EQ(clock.ReadAt(0), 0);
  EXPECT_EQ(clock.ReadAt(14'625'000 - 1), 0);
  EXPECT_EQ(clock.ReadAt(14'625'000), 15'625'000);
  EXPECT_EQ(clock.ReadAt(-2 * kNsPerMs), -15'625'000);  // floor, not truncation
  // The first true time a read reaches host time 20 ms is when the exact clock reaches the
  // next step, 31.25 ms, i.e. true 30.25 ms.
  EXPECT_EQ(clock.FirstTrueTimeReading(20 * kNsPerMs), 30'250'000);
  EXPECT_GE(clock.ReadAt(clock.FirstTrueTimeReading(20 * kNsPerMs)), 20 * kNsPerMs);
  EXPECT_LT(clock.ReadAt(clock.FirstTrueTimeReading(20 * kNsPerMs) - 1), 20 * kNsPerMs);
}

TEST(HostClockTest, ReadsAreMonotonic) {
  Simulator simulator;
  const HostClock clock(
      simulator, ClockConfig{.offset_ms = -7.0, .drift_ppm = -99.0, .read_granularity_us = 1.0});
  TimeNs previous = clock.ReadAt(0);
  for (TimeNs t = 1; t < 5'000'000; t += 37) {
    const TimeNs read = clock.ReadAt(t);
    ASSERT_GE(read, previous) << t;
    previous = read;
  }
}

TEST(HostClockTest, InvalidConfigurationThrows) {
  Simulator simulator;
  EXPECT_THROW(HostClock(simulator, ClockConfig{.drift_ppm = 2e5}), std::invalid_argument);
  EXPECT_THROW(HostClock(simulator, ClockConfig{.offset_ms = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(HostClock(simulator, ClockConfig{.read_granularity_us = -1.0}),
               std::invalid_argument);
  EXPECT_THROW(HostClock(simulator, ClockConfig{.wakeup_latency_us_std = 5.0}),
               std::invalid_argument);
  EXPECT_THROW(HostClock(simulator, ClockConfig{.timer_tick_us = INFINITY}), std::invalid_argument);
  EXPECT_THROW(HostClock(simulator, ClockConfig{.stall_pct = 150.0}), std::invalid_argument);
  EXPECT_THROW(HostClock(simulator, ClockConfig{.stall_ms_std = 1.0}), std::invalid_argument);
  EXPECT_NO_THROW(HostClock(simulator, ClockConfig{}));
}

TEST(HostClockTest, StepRounding) {
  EXPECT_EQ(FloorToStep(7, 5), 5);
  EXPECT_EQ(FloorToStep(-7, 5), -10);
  EXPECT_EQ(FloorToStep(-10, 5), -10);
  EXPECT_EQ(CeilToStep(7, 5), 10);
  EXPECT_EQ(CeilToStep(-7, 5), -5);
  EXPECT_EQ(CeilToStep(10, 5), 10);
}

// The clock's configuration problems, named as the scenario file names them.
TEST(HostClockTest, ConfigProblemsNameTheField) {
  ClockConfig config;
  EXPECT_TRUE(config.Problems().empty());
  config.drift_ppm = 1e5;  // the bound
  EXPECT_TRUE(config.Problems().empty());
  config.wakeup_latency_us_std = 10.0;  // a spread without a mean
  config.stall_pct = 101.0;
  ASSERT_EQ(config.Problems().size(), 2u);
  EXPECT_EQ(config.Problems()[0].field, "stall_pct");
  EXPECT_EQ(config.Problems()[1].field, "wakeup_latency_us_std");
  EXPECT_EQ(config.Problems()[1].message, "a spread (> 0) needs wakeup_latency_us_mean > 0");
}

}  // namespace
}  // namespace trigait::netsim
