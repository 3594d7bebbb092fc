#include "netsim/lognormal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace trigait::netsim {
namespace {

struct Moments {
  double mean;
  double stddev;
  double fraction_below;  // of the samples below `below`
};

Moments Measure(const LogNormal& distribution, std::uint64_t seed, int count, double below) {
  core::Rng rng(seed);
  double sum = 0.0;
  double sum_squares = 0.0;
  int count_below = 0;
  for (int i = 0; i < count; ++i) {
    const double x = distribution.Sample(rng);
    sum += x;
    sum_squares += x * x;
    if (x < below) ++count_below;
  }
  const double mean = sum / count;
  return {mean, std::sqrt(sum_squares / count - mean * mean),
          static_cast<double>(count_below) / count};
}

TEST(LogNormalTest, ParametersFollowTheMomentFormulas) {
  const LogNormal d = LogNormal::FromMeanStd(0.2, 0.05);
  const double sigma_squared = std::log(1.0 + 0.0625);
  EXPECT_NEAR(d.sigma(), std::sqrt(sigma_squared), 1e-12);
  EXPECT_NEAR(d.mu(), std::log(0.2) - sigma_squared / 2.0, 1e-12);
  // And they give back the moments: E = exp(mu + s^2/2), Var = (exp(s^2) - 1) E^2.
  EXPECT_NEAR(std::exp(d.mu() + d.sigma() * d.sigma() / 2.0), 0.2, 1e-12);
  EXPECT_NEAR(std::sqrt(std::expm1(d.sigma() * d.sigma())) * 0.2, 0.05, 1e-12);
}

TEST(LogNormalTest, SampleMomentsMatchMeanAndStd) {
  // 200000 samples. CV 0.25: the standard error of the mean is 0.25/sqrt(2e5) = 0.06 % of the
  // mean, bound 1 %; the std estimate's relative error is ~0.2 %, bound 3 %. CV 1
  // (sigma^2 = ln 2, kurtosis 41): mean error 0.22 %, bound 2 %; std error ~0.7 %, bound 5 %.
  struct Case {
    double mean, stddev, mean_bound, std_bound;
  };
  // The shape too: half the samples lie below the log-normal median mean / sqrt(1 + CV^2)
  // (binomial sd sqrt(0.25 / 2e5) = 0.0011, bound 5 sd); a normal of the same moments would put
  // 45 % (CV 0.25) or 38 % (CV 1) below it.
  for (const Case& c : {Case{0.2, 0.05, 0.01, 0.03}, Case{1.0, 1.0, 0.02, 0.05}}) {
    const LogNormal d = LogNormal::FromMeanStd(c.mean, c.stddev);
    const double cv = c.stddev / c.mean;
    const Moments m = Measure(d, 7, 200'000, c.mean / std::sqrt(1.0 + cv * cv));
    EXPECT_NEAR(m.mean, c.mean, c.mean * c.mean_bound) << c.mean << " " << c.stddev;
    EXPECT_NEAR(m.stddev, c.stddev, c.stddev * c.std_bound) << c.mean << " " << c.stddev;
    EXPECT_NEAR(m.fraction_below, 0.5, 5 * 0.0011) << c.mean << " " << c.stddev;
  }
}

TEST(LogNormalTest, DegenerateCasesAreConstantAndDrawNothing) {
  core::Rng rng(1);
  core::Rng untouched(1);
  EXPECT_EQ(LogNormal().Sample(rng), 0.0);
  EXPECT_EQ(LogNormal::FromMeanStd(0.0, 0.0).Sample(rng), 0.0);
  EXPECT_EQ(LogNormal::FromMeanStd(3.5, 0.0).Sample(rng), 3.5);
  EXPECT_EQ(rng.NextU64(), untouched.NextU64());
}

TEST(LogNormalTest, InvalidParametersThrow) {
  EXPECT_THROW(LogNormal::FromMeanStd(-1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(LogNormal::FromMeanStd(1.0, -0.1), std::invalid_argument);
  EXPECT_THROW(LogNormal::FromMeanStd(0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(LogNormal::FromMeanStd(std::nan(""), 0.1), std::invalid_argument);
  EXPECT_THROW(LogNormal::FromMeanStd(1.0, INFINITY), std::invalid_argument);
}

TEST(LogNormalTest, DeterministicBySeed) {
  const LogNormal d = LogNormal::FromMeanStd(1.0, 0.5);
  core::Rng a(42);
  core::Rng b(42);
  core::Rng c(43);
  bool any_different = false;
  for (int i = 0; i < 100; ++i) {
    const double x = d.Sample(a);
    EXPECT_EQ(x, d.Sample(b));
    any_different = any_different || x != d.Sample(c);
  }
  EXPECT_TRUE(any_different);
}

}  // namespace
}  // namespace trigait::netsim
