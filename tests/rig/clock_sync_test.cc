#include "rig/clock_sync.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "core/random.h"

namespace trigait::rig {
namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::kNsPerUs;
using core::TimeNs;

// A client clock against true time (= the server clock here):
//   client = true + offset_client + drift * true, so server - client = -(offset_client + drift t).
struct Link {
  TimeNs client_offset_ns = 0;
  double client_drift_ppm = 0.0;
  TimeNs ClientAt(TimeNs true_ns) const {
    return true_ns + client_offset_ns +
           std::llround(static_cast<double>(true_ns) * client_drift_ppm * 1e-6);
  }
  // Feeds one exchange that starts at true time t with the given one-way delays.
  bool Exchange(ClockSyncEstimator& e, TimeNs t, TimeNs up_ns, TimeNs down_ns,
                TimeNs hold_ns = 50 * kNsPerUs) const {
    const TimeNs t1 = ClientAt(t);
    const TimeNs t2 = t + up_ns;
    const TimeNs t3 = t2 + hold_ns;
    const TimeNs t4 = ClientAt(t3 + down_ns);
    return e.AddSample(t1, t2, t3, t4);
  }
  // The true server - client offset at true time t.
  TimeNs TrueError(const ClockSyncEstimator& e, TimeNs t) const {
    return e.ToSynced(ClientAt(t)) - t;
  }
};

TEST(ClockSyncTest, SingleExchangeFollowsEquations5To7) {
  ClockSyncEstimator e;
  // T1 = 1000, T2 = 5000, T3 = 5100, T4 = 1500: t = (4000 - (-3600)) / 2 = 3800, d = 400.
  EXPECT_TRUE(e.AddSample(1000, 5000, 5100, 1500));
  EXPECT_EQ(e.last_offset_ns(), 3800);
  EXPECT_DOUBLE_EQ(e.last_delay_ms(), 400e-6);
  EXPECT_FALSE(e.synchronized());  // min_samples = 4
  EXPECT_EQ(e.ToSynced(1250), 1250 + 3800);
  EXPECT_EQ(e.ToHost(e.ToSynced(777'777)), 777'777);
}

TEST(ClockSyncTest, ConvergesToOffsetAndDriftWithSymmetricDelay) {
  // Client 2.5 s ahead and 80 ppm fast; delays symmetric, 300 us each way plus iid jitter of
  // up to 40 us each way. Until the samples span min_drift_span_s = 1 s the drift is taken as
  // 0, and the first drift fits rest on a short span, so in the first three poll intervals the
  // error may reach 80 ppm x 2 s = 160 us plus jitter; from then on the weighted fit over 16
  // samples pins the offset and the drift. Measured over the 20 seeds: at most 93 us in the
  // first three intervals, 19 us after, the drift within 1.4 ppm; bounds 150 us, 30 us and
  // 2.5 ppm (an estimator that ignored the drift would be 80 us off within one interval).
  const Link link{2'500 * kNsPerMs, 80.0};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    core::Rng rng(seed);
    ClockSyncEstimator e;
    TimeNs t = 10 * kNsPerS;
    for (int i = 0; i < 8; ++i, t += 20 * kNsPerMs) {  // the burst
      const TimeNs jitter_up = static_cast<TimeNs>(rng.Uniform(0, 40e3));
      const TimeNs jitter_down = static_cast<TimeNs>(rng.Uniform(0, 40e3));
      link.Exchange(e, t, 300 * kNsPerUs + jitter_up, 300 * kNsPerUs + jitter_down);
    }
    ASSERT_TRUE(e.synchronized());
    EXPECT_LT(std::abs(link.TrueError(e, t)), 50 * kNsPerUs) << "seed " << seed;
    for (int i = 0; i < 30; ++i, t += kNsPerS) {  // the polls
      const TimeNs jitter_up = static_cast<TimeNs>(rng.Uniform(0, 40e3));
      const TimeNs jitter_down = static_cast<TimeNs>(rng.Uniform(0, 40e3));
      link.Exchange(e, t, 300 * kNsPerUs + jitter_up, 300 * kNsPerUs + jitter_down);
      // Check the estimate throughout the next poll interval (extrapolated with the drift).
      const TimeNs bound = i < 3 ? 150 * kNsPerUs : 30 * kNsPerUs;
      for (TimeNs dt = 0; dt <= kNsPerS; dt += 250 * kNsPerMs) {
        EXPECT_LT(std::abs(link.TrueError(e, t + dt)), bound) << "seed " << seed << " i " << i;
      }
    }
    // The server clock runs slow against the client: drift = 1/(1 + 80e-6) - 1 ~ -80 ppm.
    EXPECT_NEAR(e.drift_ppm(), -80.0, 2.5) << "seed " << seed;
  }
}

// A jittery LAN (paper_walk's link: one-way delays 350 us mean, 150 us std, independent each
// way) and a 75 ppm client. A drift fitted from the burst and one poll a second later turned
// one sample's ~0.1 ms offset noise into a rate error of hundreds of ppm (measured: 377 ppm,
// 0.78 ms error, growing). Bound: the error stays below 0.4 ms throughout 30 s for 20 seeds
// (one sample's offset noise is ~0.11 ms std: (up - down) / 2; until the drift is pinned down
// the offset rests on the newest samples and drifts 75 us per poll interval), and the drift is
// within 20 ppm at the end.
TEST(ClockSyncTest, JitteryLinkNeverGivesAWildDrift) {
  const Link link{-40 * kNsPerMs, 75.0};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    core::Rng rng(seed);
    auto delay = [&]() { return static_cast<TimeNs>(std::max(60e3, rng.Normal(350e3, 150e3))); };
    ClockSyncEstimator e;
    TimeNs t = kNsPerS;
    for (int i = 0; i < 8; ++i, t += 20 * kNsPerMs) link.Exchange(e, t, delay(), delay());
    ASSERT_TRUE(e.synchronized());
    for (int i = 0; i < 30; ++i, t += kNsPerS) {
      link.Exchange(e, t, delay(), delay());
      for (TimeNs dt = 0; dt <= kNsPerS; dt += 100 * kNsPerMs) {
        ASSERT_LT(std::abs(link.TrueError(e, t + dt)), 400 * kNsPerUs)
            << "seed " << seed << " poll " << i;
      }
    }
    EXPECT_NEAR(e.drift_ppm(), -75.0, 20.0) << "seed " << seed;
  }
}

TEST(ClockSyncTest, ExactSymmetricDelayGivesExactOffset) {
  const Link link{-123 * kNsPerMs, 0.0};
  ClockSyncEstimator e;
  for (int i = 0; i < 8; ++i) link.Exchange(e, kNsPerS + i * 20 * kNsPerMs, 400'000, 400'000);
  EXPECT_LE(std::abs(link.TrueError(e, 2 * kNsPerS)), 1);
  EXPECT_NEAR(e.min_delay_ms(), 0.8, 1e-9);
}

// The limit of any two-way exchange (TIMING.md): a constant path asymmetry biases the offset
// by (d_up - d_down) / 2, and no filter can see it.
TEST(ClockSyncTest, AsymmetricDelayBiasIsHalfTheDifference) {
  const Link link{5 * kNsPerS, 0.0};
  ClockSyncEstimator e;
  const TimeNs up = 900 * kNsPerUs;
  const TimeNs down = 100 * kNsPerUs;
  for (int i = 0; i < 16; ++i) link.Exchange(e, kNsPerS + i * 200 * kNsPerMs, up, down);
  ASSERT_TRUE(e.synchronized());
  EXPECT_NEAR(static_cast<double>(link.TrueError(e, 5 * kNsPerS)),
              static_cast<double>(up - down) / 2.0, 2.0);
}

TEST(ClockSyncTest, HighDelaySamplesAreRejectedAndDoNotBiasTheFit) {
  // Low-delay samples with symmetric 200 us paths, and every other one delayed by 5 ms on
  // the way up only (queueing): those carry a 2.5 ms offset error and must be rejected.
  const Link link{0, 0.0};
  ClockSyncEstimator e;
  int rejected = 0;
  for (int i = 0; i < 16; ++i) {
    const bool congested = i % 2 == 1;
    const bool accepted =
        link.Exchange(e, kNsPerS + i * 100 * kNsPerMs, congested ? 5200 * kNsPerUs : 200 * kNsPerUs,
                      200 * kNsPerUs);
    if (congested && !accepted) ++rejected;
    if (!congested) {
      EXPECT_TRUE(accepted);
    }
  }
  EXPECT_EQ(rejected, 8);
  EXPECT_EQ(e.rejected(), 8u);
  EXPECT_LE(std::abs(link.TrueError(e, 3 * kNsPerS)), 1);
}

TEST(ClockSyncTest, ImpossibleSamplesAreRejected) {
  ClockSyncEstimator e;
  EXPECT_FALSE(e.AddSample(1000, 0, 10, 900));     // t4 < t1
  EXPECT_FALSE(e.AddSample(1000, 50, 10, 2000));   // t3 < t2
  EXPECT_FALSE(e.AddSample(1000, 0, 5000, 2000));  // hold longer than the round trip
  EXPECT_FALSE(e.AddSample(INT64_MIN, INT64_MAX, INT64_MAX, INT64_MAX));  // garbage
  EXPECT_EQ(e.rejected(), 4u);
  EXPECT_EQ(e.window_samples(), 0u);
  EXPECT_EQ(e.ToSynced(12345), 12345);  // no sample: identity
}

TEST(ClockSyncTest, PersistentStepRestartsTheEstimator) {
  // The server's clock steps by +50 ms: after step_after_samples = 3 consecutive disagreeing
  // samples the estimator restarts on them and follows the new offset.
  Link link{0, 0.0};
  ClockSyncEstimator e;
  TimeNs t = kNsPerS;
  for (int i = 0; i < 10; ++i, t += 100 * kNsPerMs) link.Exchange(e, t, 200'000, 200'000);
  ASSERT_TRUE(e.synchronized());
  link.client_offset_ns = -50 * kNsPerMs;               // client now 50 ms behind the server
  EXPECT_FALSE(link.Exchange(e, t, 200'000, 200'000));  // 1st far sample: held out of the fit
  t += 100 * kNsPerMs;
  EXPECT_LE(std::abs(link.TrueError(e, t)), 50 * kNsPerMs + 10);  // still the old model
  EXPECT_GE(std::abs(link.TrueError(e, t)), 50 * kNsPerMs - 10);
  link.Exchange(e, t, 200'000, 200'000);
  t += 100 * kNsPerMs;
  link.Exchange(e, t, 200'000, 200'000);  // 3rd: restart
  EXPECT_EQ(e.restarts(), 1u);
  t += 100 * kNsPerMs;
  link.Exchange(e, t, 200'000, 200'000);
  EXPECT_TRUE(e.synchronized());
  EXPECT_LE(std::abs(link.TrueError(e, t)), 1);
}

// Every drift the loader accepts is tracked: a client 1000 ppm slow against a server 1000 ppm
// fast (2000 ppm apart) is followed without a restart, to the nanosecond on an exact link once
// the drift is fitted (the clamp, 2500 ppm, is beyond it; at the former 500 ppm the residual
// drift times the window's age was milliseconds of error).
TEST(ClockSyncTest, TwoThousandPpmIsTracked) {
  Link link{0, -2000.0};
  ClockSyncEstimator e;
  TimeNs t = kNsPerS;
  for (int i = 0; i < 8; ++i, t += 20 * kNsPerMs) link.Exchange(e, t, 200'000, 200'000);
  for (int i = 0; i < 10; ++i, t += kNsPerS) link.Exchange(e, t, 200'000, 200'000);
  EXPECT_EQ(e.restarts(), 0u);
  EXPECT_NEAR(e.drift_ppm(), 2000.0 / (1.0 - 2000e-6), 0.01);
  EXPECT_LE(std::abs(link.TrueError(e, t)), 2);
}

// A step of 4 ms (below the former 5 ms threshold) restarts the estimator after three samples
// instead of being fitted as drift, once the drift is known.
TEST(ClockSyncTest, AFourMillisecondStepIsAStep) {
  Link link{0, 30.0};
  ClockSyncEstimator e;
  TimeNs t = kNsPerS;
  for (int i = 0; i < 8; ++i, t += 20 * kNsPerMs) link.Exchange(e, t, 200'000, 200'000);
  for (int i = 0; i < 4; ++i, t += kNsPerS) link.Exchange(e, t, 200'000, 200'000);
  ASSERT_TRUE(e.synchronized());
  link.client_offset_ns = -4 * kNsPerMs;
  for (int i = 0; i < 3; ++i, t += kNsPerS) link.Exchange(e, t, 200'000, 200'000);
  EXPECT_EQ(e.restarts(), 1u);
  for (int i = 0; i < 2; ++i, t += kNsPerS) link.Exchange(e, t, 200'000, 200'000);
  EXPECT_LE(std::abs(link.TrueError(e, t)), 100 * kNsPerUs);
}

TEST(ClockSyncTest, ToHostInvertsToSyncedWithDrift) {
  const Link link{3 * kNsPerS, -150.0};
  ClockSyncEstimator e;
  for (int i = 0; i < 16; ++i) link.Exchange(e, i * 500 * kNsPerMs, 100'000, 100'000);
  EXPECT_NEAR(e.drift_ppm(), 150.0, 0.5);
  for (TimeNs h = 0; h < 20 * kNsPerS; h += 1'234'567'891) {
    EXPECT_LE(std::abs(e.ToHost(e.ToSynced(h)) - h), 1);
  }
}

// The estimate depends on the samples of its window, and only on them: an estimator fed all
// 40 exchanges and one fed only the last window_size = 16 of them agree to the rounding of
// their different bases (1 ns), other delays move the estimate, and every estimate stays
// within the exchanges' own error bound (half the delay asymmetry, here at most
// (1 ms - 0.1 ms) / 2, plus 30 ppm over at most 0.3 s since the last sample).
TEST(ClockSyncTest, EstimateDependsOnTheWindowsSamplesOnly) {
  const Link link{1 * kNsPerS, 30.0};
  constexpr int kExchanges = 40;
  auto feed = [&link](ClockSyncEstimator& e, std::uint64_t seed, int first) {
    core::Rng rng(seed);
    for (int i = 0; i < kExchanges; ++i) {
      const auto up = static_cast<TimeNs>(rng.Uniform(1e5, 1e6));
      const auto down = static_cast<TimeNs>(rng.Uniform(1e5, 1e6));
      if (i >= first) link.Exchange(e, i * 300 * kNsPerMs, up, down);
    }
  };
  ClockSyncEstimator a, window_only, c;
  feed(a, 7, 0);
  feed(window_only, 7, kExchanges - ClockSyncConfig{}.window_size);
  feed(c, 8, 0);
  ASSERT_EQ(a.window_samples(), window_only.window_samples());
  ASSERT_TRUE(a.synchronized());
  ASSERT_TRUE(window_only.synchronized());
  const TimeNs at = 12 * kNsPerS;  // just past the samples' span (0 to 11.7 s)
  EXPECT_LE(std::abs(a.ToSynced(link.ClientAt(at)) - window_only.ToSynced(link.ClientAt(at))), 1);
  EXPECT_NEAR(a.drift_ppm(), window_only.drift_ppm(), 1e-6);
  EXPECT_NE(a.ToSynced(link.ClientAt(at)), c.ToSynced(link.ClientAt(at)));
  for (const ClockSyncEstimator* e : {&a, &c}) {
    EXPECT_LE(std::abs(link.TrueError(*e, at)), 450 * kNsPerUs + 9 * kNsPerUs);
  }
}

// The configuration's own problems, as the scenario loader reports them: the field, the value
// and the rule, and the limits between the fields (a window or a burst shorter than
// min_samples cannot synchronize).
TEST(ClockSyncTest, ConfigProblemsNameTheFieldAndTheRule) {
  ClockSyncConfig c;
  EXPECT_TRUE(c.Problems().empty());
  c.window_size = 3;  // below min_samples = 4
  ASSERT_EQ(c.Problems().size(), 1u);
  EXPECT_EQ(c.Problems()[0].field, "window_size");
  EXPECT_EQ(c.Problems()[0].message, "must be at least min_samples (4), got 3");
  c.window_size = 4;  // exactly min_samples: accepted
  EXPECT_TRUE(c.Problems().empty());
  EXPECT_NO_THROW(ClockSyncEstimator{c});
  c = {};
  c.burst_count = 3;
  ASSERT_EQ(c.Problems().size(), 1u);
  EXPECT_EQ(c.Problems()[0].field, "burst_count");
  EXPECT_THROW(ClockSyncEstimator{c}, std::invalid_argument);
  c.burst_count = 4;
  EXPECT_TRUE(c.Problems().empty());
  c = {};
  c.poll_interval_s = 0.0;
  c.burst_interval_ms = std::nan("");
  ASSERT_EQ(c.Problems().size(), 2u);
  EXPECT_EQ(c.Problems()[0].field, "burst_interval_ms");
  EXPECT_EQ(c.Problems()[1].field, "poll_interval_s");
}

TEST(ClockSyncTest, RejectsBadConfiguration) {
  ClockSyncConfig c;
  c.window_size = 1;
  EXPECT_THROW(ClockSyncEstimator{c}, std::invalid_argument);
  c = {};
  c.min_samples = 17;
  EXPECT_THROW(ClockSyncEstimator{c}, std::invalid_argument);
  c = {};
  c.weight_floor_us = 0.0;
  EXPECT_THROW(ClockSyncEstimator{c}, std::invalid_argument);
  c = {};
  c.reject_excess_factor = std::nan("");
  EXPECT_THROW(ClockSyncEstimator{c}, std::invalid_argument);
}

}  // namespace
}  // namespace trigait::rig
