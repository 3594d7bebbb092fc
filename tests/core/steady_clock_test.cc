#include "core/os/steady_clock.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace trigait::core::os {
namespace {

TEST(SteadyClockTest, MonotonicAndOnTheRawSteadyClock) {
  const SteadyClock clock;
  TimeNs previous = clock.NowNs();
  for (int i = 0; i < 100000; ++i) {
    const TimeNs now = clock.NowNs();
    ASSERT_GE(now, previous);
    previous = now;
  }
  // Unskewed, it is the raw steady clock (read in between).
  const TimeNs before = SteadyClock::RawSteadyNs();
  const TimeNs now = clock.NowNs();
  const TimeNs after = SteadyClock::RawSteadyNs();
  EXPECT_LE(before, now);
  EXPECT_LE(now, after);
}

TEST(SteadyClockTest, OffsetAndDriftMapping) {
  const SteadyClock skewed(5 * kNsPerS, 100.0);
  // now = offset + raw + round(drift_ppm * 1e-6 * raw): exact arithmetic on chosen raws.
  EXPECT_EQ(skewed.FromRawSteadyNs(0), 5 * kNsPerS);
  EXPECT_EQ(skewed.FromRawSteadyNs(1'000'000'000'000),
            5 * kNsPerS + 1'000'000'000'000 + 100'000'000);
  const SteadyClock slow(-kNsPerS, -20.0);
  EXPECT_EQ(slow.FromRawSteadyNs(1'000'000'000), -kNsPerS + 1'000'000'000 - 20'000);
  // A skewed clock reads within its mapping of the raw clock read around it.
  const TimeNs before = SteadyClock::RawSteadyNs();
  const TimeNs now = skewed.NowNs();
  const TimeNs after = SteadyClock::RawSteadyNs();
  EXPECT_LE(skewed.FromRawSteadyNs(before), now);
  EXPECT_LE(now, skewed.FromRawSteadyNs(after));
  EXPECT_EQ(skewed.offset_ns(), 5 * kNsPerS);
  EXPECT_EQ(skewed.drift_ppm(), 100.0);
}

TEST(SteadyClockTest, MonotonicWithNegativeDrift) {
  const SteadyClock clock(0, -99999.0);
  TimeNs previous = clock.FromRawSteadyNs(1'000'000'000'000);
  for (TimeNs raw = 1'000'000'000'001; raw < 1'000'000'100'000; ++raw) {
    const TimeNs now = clock.FromRawSteadyNs(raw);
    ASSERT_GE(now, previous) << raw;
    previous = now;
  }
}

TEST(SteadyClockTest, RejectsImpossibleDrift) {
  EXPECT_THROW(SteadyClock(0, 1e5), std::invalid_argument);
  EXPECT_THROW(SteadyClock(0, -2e6), std::invalid_argument);
  EXPECT_THROW(SteadyClock(0, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_NO_THROW(SteadyClock(0, 500.0));
}

TEST(SteadyClockTest, RealtimeIsAfter2020) {
  // 2020-01-01 in ns since 1970: the realtime read is a calendar time, not the steady one.
  EXPECT_GT(SteadyClock::RawRealtimeNs(), 1'577'836'800LL * kNsPerS);
}

}  // namespace
}  // namespace trigait::core::os
