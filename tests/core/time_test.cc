#include "core/time.h"

#include <gtest/gtest.h>

namespace trigait::core {
namespace {

TEST(TimeTest, UnitConstants) {
  EXPECT_EQ(kNsPerUs, 1'000);
  EXPECT_EQ(kNsPerMs, 1'000'000);
  EXPECT_EQ(kNsPerS, 1'000'000'000);
}

TEST(TimeTest, NsToSecondsAndMilliseconds) {
  EXPECT_DOUBLE_EQ(NsToSeconds(1'500'000'000), 1.5);
  EXPECT_DOUBLE_EQ(NsToSeconds(-250'000'000), -0.25);
  EXPECT_DOUBLE_EQ(NsToMs(2'500'000), 2.5);
  EXPECT_DOUBLE_EQ(NsToMs(-1), -1e-6);
  EXPECT_EQ(NsToSeconds(0), 0.0);
}

TEST(TimeTest, ToNanosecondsRoundsToNearestHalfAwayFromZero) {
  // Exact values.
  EXPECT_EQ(SecondsToNs(1.5), 1'500'000'000);
  EXPECT_EQ(SecondsToNs(-2.0), -2'000'000'000);
  EXPECT_EQ(MsToNs(0.25), 250'000);
  EXPECT_EQ(MsToNs(-15.625), -15'625'000);
  // Fractions of a ns round to the nearest ns (1.2e-9 s is not exact in binary: 1 ns).
  EXPECT_EQ(SecondsToNs(1.2e-9), 1);
  EXPECT_EQ(SecondsToNs(1.7e-9), 2);
  EXPECT_EQ(MsToNs(0.0000004), 0);
  EXPECT_EQ(MsToNs(0.0000006), 1);
  // Halves round away from zero, like llround (0.0000005 * 1e6 and 0.0000015 * 1e6 are exactly
  // 0.5 and 1.5 in double).
  EXPECT_EQ(MsToNs(0.0000005), 1);
  EXPECT_EQ(MsToNs(-0.0000015), -2);
  // The paper's 60 ms cycle and a day, both exact.
  EXPECT_EQ(MsToNs(60.0), 60 * kNsPerMs);
  EXPECT_EQ(SecondsToNs(86'400.0), 86'400 * kNsPerS);
}

TEST(TimeTest, RoundTripOfWholeMilliseconds) {
  for (TimeNs ms = -5000; ms <= 5000; ms += 7) {
    ASSERT_EQ(MsToNs(NsToMs(ms * kNsPerMs)), ms * kNsPerMs) << ms;
  }
}

}  // namespace
}  // namespace trigait::core
