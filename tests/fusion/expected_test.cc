#include "fusion/expected.h"

#include <gtest/gtest.h>

#include <iterator>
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
                              FusionError::kNonFiniteResult, FusionError::kTooFewViews,
                              FusionError::kInconsistentViews, FusionError::kNoConvergence}) {
    const std::string name(FusionErrorName(e));
    EXPECT_FALSE(name.empty());
    EXPECT_EQ(name.find_first_not_of("abcdefghijklmnopqrstuvwxyz_"), std::string::npos) << name;
    names.insert(name);
  }
  EXPECT_EQ(names.size(), 8u);
  EXPECT_EQ(FusionErrorName(FusionError::kNegativeRadicand), "negative_radicand");
  EXPECT_EQ(FusionErrorName(FusionError::kInvalidReading), "invalid_reading");
  EXPECT_EQ(FusionErrorName(FusionError::kNonFiniteInput), "non_finite_input");
  EXPECT_EQ(FusionErrorName(FusionError::kDegenerateGeometry), "degenerate_geometry");
  EXPECT_EQ(FusionErrorName(FusionError::kNonFiniteResult), "non_finite_result");
  EXPECT_EQ(FusionErrorName(FusionError::kTooFewViews), "too_few_views");
  EXPECT_EQ(FusionErrorName(FusionError::kInconsistentViews), "inconsistent_views");
  EXPECT_EQ(FusionErrorName(FusionError::kNoConvergence), "no_convergence");
  // A value outside the enumeration (e.g. a corrupted one) has a name too.
  EXPECT_EQ(FusionErrorName(static_cast<FusionError>(99)), "unknown");
}

TEST(ExpectedTest, AllFusionErrorsListsEachErrorOnce) {
  std::set<FusionError> listed(std::begin(kAllFusionErrors), std::end(kAllFusionErrors));
  EXPECT_EQ(std::size(kAllFusionErrors), 8u);
  EXPECT_EQ(listed,
            (std::set<FusionError>{FusionError::kInvalidReading, FusionError::kNonFiniteInput,
                                   FusionError::kDegenerateGeometry, FusionError::kNegativeRadicand,
                                   FusionError::kNonFiniteResult, FusionError::kTooFewViews,
                                   FusionError::kInconsistentViews, FusionError::kNoConvergence}));
}

TEST(ExpectedTest, ErrorConvertsToFalse) {
  const Expected<int> error = FusionError::kDegenerateGeometry;
  EXPECT_FALSE(static_cast<bool>(error));
  const Expected<int> zero = 0;  // a falsy value is still a value
  EXPECT_TRUE(static_cast<bool>(zero));
  EXPECT_EQ(zero.value(), 0);
}

}  // namespace
}  // namespace trigait::fusion
