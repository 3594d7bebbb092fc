#include "fusion/expected.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace trigait::fusion {
namespace {

TEST(ExpectedTest, HoldsValueOrError) {
  const Expected<double> value = 2.5;
  ASSERT_TRUE(value.has_value());
  EXPECT_TRUE(static_cast<bool>(value));
  EXPECT_EQ(value.value(), 2.5);
  const Expected<double> error = FusionError::kNegativeRadicand;
  ASSERT_FALSE(error.has_value());
  EXPECT_EQ(error.error(), FusionError::kNegativeRadicand);
}

TEST(ExpectedTest, ErrorNamesAreDistinctSnakeCase) {
  std::set<std::string> names;
  for (const FusionError e : {FusionError::kInvalidReading, FusionError::kNonFiniteInput,
                              FusionError::kDegenerateGeometry, FusionError::kNegativeRadicand,
                              FusionError::kNonFiniteResult}) {
    const std::string name(FusionErrorName(e));
    EXPECT_FALSE(name.empty());
    EXPECT_EQ(name.find_first_not_of("abcdefghijklmnopqrstuvwxyz_"), std::string::npos) << name;
    names.insert(name);
  }
  EXPECT_EQ(names.size(), 5u);
  EXPECT_EQ(FusionErrorName(FusionError::kNegativeRadicand), "negative_radicand");
}

}  // namespace
}  // namespace trigait::fusion
