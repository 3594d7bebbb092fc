#include "core/config_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "core/sensor_frame.h"

namespace trigait::core {
namespace {

TEST(ConfigCheckTest, RangesIncludeTheirBoundsAndNameTheValue) {
  ConfigCheck check;
  check.Range("at_low", 1.0, 1.0, 2.0)
      .Range("at_high", 2.0, 1.0, 2.0)
      .Range("below", 0.5, 1.0, 2.0)
      .Range("nan", std::nan(""), -1e9, 1e9)
      .Range("inf", INFINITY, -1e9, 1e9)
      .IntRange("count", 3, 4, 4096)
      .IntRange("count_at_bound", 4, 4, 4096);
  const ConfigProblems& problems = check.problems();
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_EQ(problems[0].field, "below");
  EXPECT_EQ(problems[0].message, "must be between 1 and 2, got 0.5");
  EXPECT_EQ(problems[1].field, "nan");
  EXPECT_EQ(problems[2].field, "inf");
  EXPECT_EQ(problems[2].message, "must be between -1000000000 and 1000000000, got inf");
  EXPECT_EQ(problems[3].message, "must be an integer between 4 and 4096, got 3");
}

TEST(ConfigCheckTest, NestedProblemsArePrefixedAndTheFirstIsThrown) {
  ConfigCheck inner;
  inner.Require(false, "window_size", "is too small");
  ConfigCheck outer;
  outer.Require(true, "fine", "never").Nested("sync", inner.problems());
  ASSERT_EQ(outer.problems().size(), 1u);
  EXPECT_EQ(outer.problems()[0].field, "sync.window_size");
  EXPECT_NO_THROW(ThrowIfInvalid("client", {}));
  try {
    ThrowIfInvalid("client", outer.problems());
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "client: 'sync.window_size' is too small");
  }
}

TEST(ConfigCheckTest, FormatNumberKeepsTenSignificantDigits) {
  EXPECT_EQ(FormatNumber(95.0), "95");
  EXPECT_EQ(FormatNumber(0.3), "0.3");
  EXPECT_EQ(FormatNumber(-1e-3), "-0.001");
  EXPECT_EQ(FormatNumber(1e12), "1e+12");
  EXPECT_EQ(FormatNumber(365.456), "365.456");
}

// The intrinsics the renderer and the measurement can use: the defaults (Kinect v2) and the
// bounds are accepted, a principal point off the image is not.
TEST(ConfigCheckTest, CameraIntrinsicsProblems) {
  CameraIntrinsics k;
  EXPECT_TRUE(k.Problems().empty());
  k.width_px = 16;
  k.height_px = 4096;
  k.cx_px = 16.0;
  k.cy_px = 0.0;
  k.fx_px = 1.0;
  k.fy_px = 1e5;
  EXPECT_TRUE(k.Problems().empty());
  k.cx_px = 16.5;
  k.width_px = 15;
  k.fy_px = 0.0;
  ASSERT_EQ(k.Problems().size(), 3u);
  EXPECT_EQ(k.Problems()[0].field, "width_px");
  EXPECT_EQ(k.Problems()[1].field, "fy_px");
  EXPECT_EQ(k.Problems()[2].field, "cx_px");
}

}  // namespace
}  // namespace trigait::core
