#include "core/vec3.h"

#include <gtest/gtest.h>

#include <limits>

namespace trigait::core {
namespace {

TEST(Vec3Test, ArithmeticDotCrossNorm) {
  const Vec3 x{1.0, 0.0, 0.0}, y{0.0, 1.0, 0.0}, z{0.0, 0.0, 1.0};
  EXPECT_EQ(x.Cross(y), z);  // right-handed
  EXPECT_EQ(y.Cross(z), x);
  EXPECT_EQ(z.Cross(x), y);
  const Vec3 a{1.0, 2.0, 3.0}, b{-4.0, 5.0, 0.5};
  EXPECT_DOUBLE_EQ(a.Dot(b), -4.0 + 10.0 + 1.5);
  EXPECT_DOUBLE_EQ(a.Cross(b).Dot(a), 0.0);
  EXPECT_DOUBLE_EQ(a.Cross(b).Dot(b), 0.0);
  EXPECT_EQ(a + b - b, a);
  EXPECT_EQ(2.0 * a, (Vec3{2.0, 4.0, 6.0}));
  EXPECT_DOUBLE_EQ((Vec3{3.0, 4.0, 12.0}).Norm(), 13.0);
  EXPECT_FALSE((Vec3{0.0, std::numeric_limits<double>::infinity(), 0.0}).IsFinite());
}

TEST(Vec3Test, SubtractionAndFiniteness) {
  const Vec3 a{1.5, -2.0, 4.0}, b{0.5, 3.0, -1.0};
  EXPECT_EQ(a - b, (Vec3{1.0, -5.0, 5.0}));
  EXPECT_EQ(b - a, (Vec3{-1.0, 5.0, -5.0}));
  EXPECT_EQ(a.Cross(a), Vec3{});
  EXPECT_EQ(Vec3{}.Norm(), 0.0);
  EXPECT_TRUE(a.IsFinite());
  EXPECT_TRUE((Vec3{}).IsFinite());
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity()}) {
    EXPECT_FALSE((Vec3{bad, 0.0, 0.0}).IsFinite());
    EXPECT_FALSE((Vec3{0.0, bad, 0.0}).IsFinite());
    EXPECT_FALSE((Vec3{0.0, 0.0, bad}).IsFinite());
  }
}

}  // namespace
}  // namespace trigait::core
