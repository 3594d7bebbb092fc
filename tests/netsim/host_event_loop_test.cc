#include "netsim/host_event_loop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "netsim/simulator.h"

namespace trigait::netsim {
namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::kNsPerUs;
using core::TimeNs;

// A clock and a loop on one simulator.
struct Fixture {
  explicit Fixture(const ClockConfig& config, std::uint64_t seed = 1)
      : clock(simulator, config), loop(simulator, clock, core::Rng(seed)) {}
  Simulator simulator;
  HostClock clock;
  HostEventLoop loop;
};

TEST(HostEventLoopTest, FiresAtTheDeadlineOnAPerfectClock) {
  Fixture f(ClockConfig{});
  TimeNs fired_true = -1;
  TimeNs fired_host = -1;
  f.loop.CallAt(5 * kNsPerMs, [&] {
    fired_true = f.simulator.now_ns();
    fired_host = f.loop.clock().NowNs();
  });
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(fired_true, 5 * kNsPerMs);
  EXPECT_EQ(fired_host, 5 * kNsPerMs);
  EXPECT_EQ(f.loop.timers_fired(), 1U);
  EXPECT_EQ(f.loop.pending_timers(), 0U);
}

TEST(HostEventLoopTest, TimersWithDriftFireAtTheRightTrueTime) {
  // host = 2 ms + (1 + 250e-6) true: host deadline 1 s + 2 ms is reached at true 1 s / 1.00025.
  Fixture f(ClockConfig{.offset_ms = 2.0, .drift_ppm = 250.0});
  const TimeNs deadline = kNsPerS + 2 * kNsPerMs;
  TimeNs fired_true = -1;
  f.loop.CallAt(deadline, [&] {
    fired_true = f.simulator.now_ns();
    EXPECT_GE(f.loop.clock().NowNs(), deadline);
  });
  f.simulator.RunUntil(2 * kNsPerS);
  const double expected = 1e9 / 1.00025;
  EXPECT_NEAR(static_cast<double>(fired_true), expected, 1.0);
  // And it is the first such ns: one ns earlier the host clock was still before the deadline.
  EXPECT_LT(f.clock.TrueToHost(fired_true - 1), deadline);
}

TEST(HostEventLoopTest, NeverEarlyUnderDriftAndGranularity) {
  Fixture f(ClockConfig{.offset_ms = -1.234567, .drift_ppm = -87.0, .read_granularity_us = 3.0});
  int fired = 0;
  for (int i = 1; i <= 500; ++i) {
    const TimeNs deadline = i * 1'000'003;  // not aligned to the 3 us read step
    f.loop.CallAt(deadline, [&, deadline] {
      ++fired;
      EXPECT_GE(f.loop.clock().NowNs(), deadline);
      // First moment the read reaches the deadline: a ns earlier it had not.
      EXPECT_LT(f.clock.ReadAt(f.simulator.now_ns() - 1), deadline);
    });
  }
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(fired, 500);
}

TEST(HostEventLoopTest, EqualDeadlinesFireInInsertionOrderAndEarlierFirst) {
  Fixture f(ClockConfig{.wakeup_latency_us_mean = 50.0, .wakeup_latency_us_std = 30.0});
  std::vector<int> order;
  f.loop.CallAt(2 * kNsPerMs, [&] { order.push_back(3); });
  f.loop.CallAt(kNsPerMs, [&] { order.push_back(1); });
  f.loop.CallAt(kNsPerMs, [&] { order.push_back(2); });
  f.loop.CallAt(2 * kNsPerMs, [&] { order.push_back(4); });
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(order, (std::vector<int>{1, 2, 3, 4}));
}

TEST(HostEventLoopTest, CancelStopsATimer) {
  Fixture f(ClockConfig{});
  int fired = 0;
  const core::TimerId keep = f.loop.CallAt(kNsPerMs, [&] { fired += 1; });
  const core::TimerId drop = f.loop.CallAt(kNsPerMs, [&] { fired += 100; });
  EXPECT_NE(keep, 0U);
  EXPECT_NE(keep, drop);
  EXPECT_EQ(f.loop.pending_timers(), 2U);
  EXPECT_TRUE(f.loop.Cancel(drop));
  EXPECT_FALSE(f.loop.Cancel(drop));  // already cancelled
  EXPECT_FALSE(f.loop.Cancel(0));
  EXPECT_FALSE(f.loop.Cancel(12345678));
  EXPECT_EQ(f.loop.pending_timers(), 1U);
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(fired, 1);
  EXPECT_FALSE(f.loop.Cancel(keep));  // already fired
  // A reused slot gets a new id: the old one cannot cancel the new timer.
  const core::TimerId reused = f.loop.CallAt(2 * kNsPerS, [&] { fired += 10; });
  EXPECT_NE(reused, drop);
  EXPECT_NE(reused, keep);
  EXPECT_FALSE(f.loop.Cancel(drop));
  EXPECT_FALSE(f.loop.Cancel(keep));
  f.simulator.RunUntil(3 * kNsPerS);
  EXPECT_EQ(fired, 11);
}

TEST(HostEventLoopTest, CancelTheEarliestThenTheNextStillFiresOnTime) {
  Fixture f(ClockConfig{});
  TimeNs fired_at = -1;
  const core::TimerId first = f.loop.CallAt(kNsPerMs, [] { FAIL(); });
  f.loop.CallAt(3 * kNsPerMs, [&] { fired_at = f.simulator.now_ns(); });
  EXPECT_TRUE(f.loop.Cancel(first));
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(fired_at, 3 * kNsPerMs);
}

TEST(HostEventLoopTest, CallbacksCanAddAndCancelTimers) {
  Fixture f(ClockConfig{});
  std::vector<TimeNs> ticks;
  std::vector<TimeNs> extra;
  core::TimerId victim = 0;
  // A periodic 10 ms timer that re-arms itself from its callback.
  std::function<void()> tick = [&] {
    ticks.push_back(f.simulator.now_ns());
    if (ticks.size() < 5) f.loop.CallAfter(10 * kNsPerMs, tick);
  };
  f.loop.CallAt(10 * kNsPerMs, tick);
  victim = f.loop.CallAt(35 * kNsPerMs, [] { FAIL(); });
  f.loop.CallAt(20 * kNsPerMs, [&] { EXPECT_TRUE(f.loop.Cancel(victim)); });
  // A timer added by a callback with an earlier deadline than anything pending still fires.
  f.loop.CallAt(12 * kNsPerMs, [&] {
    f.loop.CallAt(13 * kNsPerMs, [&] { extra.push_back(f.simulator.now_ns()); });
  });
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(ticks, (std::vector<TimeNs>{10 * kNsPerMs, 20 * kNsPerMs, 30 * kNsPerMs, 40 * kNsPerMs,
                                        50 * kNsPerMs}));
  EXPECT_EQ(extra, (std::vector<TimeNs>{13 * kNsPerMs}));
}

TEST(HostEventLoopTest, PastDeadlineFiresNowWithoutLatency) {
  Fixture f(ClockConfig{.wakeup_latency_us_mean = 500.0, .wakeup_latency_us_std = 100.0});
  f.simulator.RunUntil(kNsPerS);
  TimeNs fired_at = -1;
  f.loop.CallAt(0, [&] { fired_at = f.simulator.now_ns(); });
  f.simulator.RunUntil(2 * kNsPerS);
  EXPECT_EQ(fired_at, kNsPerS);
}

TEST(HostEventLoopTest, FarFutureDeadlineNeverFiresAndDoesNotOverflow) {
  Fixture f(ClockConfig{.drift_ppm = 10.0, .wakeup_latency_us_mean = 5.0, .timer_tick_us = 1000.0});
  bool fired = false;
  f.loop.CallAt(std::numeric_limits<TimeNs>::max(), [&] { fired = true; });
  f.loop.CallAt(std::numeric_limits<TimeNs>::min(), [] {});
  f.simulator.RunUntil(100 * kNsPerS);
  EXPECT_FALSE(fired);
  EXPECT_EQ(f.loop.pending_timers(), 1U);
}

TEST(HostEventLoopTest, WakeupLatencyIsLateByTheConfiguredDistribution) {
  // 20000 sleeps of a 1 ms periodic timer with latency mean 94 us, std 60 us (log-normal,
  // CV 0.64): the mean's standard error is 60/sqrt(2e4) = 0.42 us, bound 2 % = 1.9 us (4.5
  // sigma); the std estimate's relative error is ~1 %, bound 6 %.
  Fixture f(ClockConfig{.wakeup_latency_us_mean = 94.0, .wakeup_latency_us_std = 60.0});
  const int count = 20'000;
  std::vector<double> late_us;
  TimeNs deadline = kNsPerMs;
  std::function<void()> tick = [&] {
    const TimeNs late_ns = f.simulator.now_ns() - deadline;
    ASSERT_GE(late_ns, 0);
    late_us.push_back(static_cast<double>(late_ns) * 1e-3);
    if (static_cast<int>(late_us.size()) < count) {
      deadline = f.loop.clock().NowNs() + kNsPerMs;
      f.loop.CallAt(deadline, tick);
    }
  };
  f.loop.CallAt(deadline, tick);
  f.simulator.RunUntil(100 * kNsPerS);
  ASSERT_EQ(static_cast<int>(late_us.size()), count);
  double sum = 0.0;
  double sum_squares = 0.0;
  for (const double x : late_us) {
    sum += x;
    sum_squares += x * x;
  }
  const double mean = sum / count;
  const double stddev = std::sqrt(sum_squares / count - mean * mean);
  EXPECT_NEAR(mean, 94.0, 94.0 * 0.02);
  EXPECT_NEAR(stddev, 60.0, 60.0 * 0.06);
}

TEST(HostEventLoopTest, TimerTickRoundsDeadlinesUp) {
  // Windows' default 15.625 ms tick: a 1 ms timer set at 0 fires at 15.625 ms.
  Fixture f(ClockConfig{.timer_tick_us = 15'625.0});
  std::vector<TimeNs> fired;
  f.loop.CallAt(kNsPerMs, [&] { fired.push_back(f.simulator.now_ns()); });
  f.loop.CallAt(15'625'000, [&] { fired.push_back(f.simulator.now_ns()); });
  f.loop.CallAt(15'625'001, [&] { fired.push_back(f.simulator.now_ns()); });
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(fired, (std::vector<TimeNs>{15'625'000, 15'625'000, 31'250'000}));
}

TEST(HostEventLoopTest, SelfReschedulingDueTimerDoesNotStallOneEvent) {
  Fixture f(ClockConfig{});
  int runs = 0;
  std::function<void()> spin = [&] {
    if (++runs < 3 * HostEventLoop::kMaxTimersPerWakeup) f.loop.CallAt(0, spin);
  };
  f.loop.CallAt(0, spin);
  EXPECT_TRUE(f.simulator.RunNext());
  EXPECT_EQ(runs, HostEventLoop::kMaxTimersPerWakeup);
  f.simulator.RunUntil(0);
  EXPECT_EQ(runs, 3 * HostEventLoop::kMaxTimersPerWakeup);
  EXPECT_EQ(f.simulator.now_ns(), 0);
}

TEST(HostEventLoopTest, StallsAddRareLongDelays) {
  // 20000 sleeps, 2 % stalls of exactly 5 ms on top of a constant 10 us latency: the count of
  // stalled wake-ups is binomial, mean 400, std 19.8; bound +/- 100 (5 sigma).
  Fixture f(ClockConfig{.wakeup_latency_us_mean = 10.0, .stall_pct = 2.0, .stall_ms_mean = 5.0});
  int stalled = 0;
  int on_time = 0;
  int fired = 0;
  TimeNs deadline = kNsPerMs;
  std::function<void()> tick = [&] {
    const TimeNs late_ns = f.simulator.now_ns() - deadline;
    if (late_ns == 10 * kNsPerUs) ++on_time;
    if (late_ns == 5 * kNsPerMs + 10 * kNsPerUs) ++stalled;
    if (++fired < 20'000) {
      deadline = f.loop.clock().NowNs() + kNsPerMs;
      f.loop.CallAt(deadline, tick);
    }
  };
  f.loop.CallAt(deadline, tick);
  f.simulator.RunUntil(1000 * kNsPerS);
  EXPECT_EQ(fired, 20'000);
  EXPECT_EQ(on_time + stalled, 20'000);
  EXPECT_NEAR(stalled, 400, 100);
}

TEST(HostEventLoopTest, CancelledTimersDoNotPileUp) {
  // A watchdog re-armed 5 s ahead and cancelled every 1 ms for 10 s never fires, and the
  // stale entries are cleaned up (without that, ~5000 would be queued).
  Fixture f(ClockConfig{});
  core::TimerId watchdog = 0;
  int fired = 0;
  std::size_t most_queued = 0;
  std::function<void()> feed = [&] {
    if (watchdog != 0) {
      EXPECT_TRUE(f.loop.Cancel(watchdog));
    }
    watchdog = f.loop.CallAfter(5 * core::kNsPerS, [&] { ++fired; });
    most_queued = std::max(most_queued, f.loop.queued_entries());
    if (f.simulator.now_ns() < 10 * kNsPerS) f.loop.CallAfter(kNsPerMs, feed);
  };
  f.loop.CallAt(0, feed);
  f.simulator.RunUntil(10 * kNsPerS);
  EXPECT_EQ(fired, 0);
  EXPECT_EQ(f.loop.pending_timers(), 1U);  // the feed stopped at 10 s; its last watchdog
  EXPECT_LE(most_queued, 1024U + 8U);
  f.simulator.RunUntil(20 * kNsPerS);
  EXPECT_EQ(fired, 1);  // the last one, no longer fed
}

TEST(HostEventLoopTest, PendingTimerLimitRefusesTheNextAndChangesNothing) {
  // kMaxPendingTimers (1e6) timers pending: one more throws std::runtime_error and leaves the
  // loop as it was; a cancel frees one place; everything pending still fires.
  Fixture f(ClockConfig{});
  std::vector<core::TimerId> ids;
  ids.reserve(HostEventLoop::kMaxPendingTimers);
  std::size_t fired = 0;
  for (std::size_t i = 0; i < HostEventLoop::kMaxPendingTimers; ++i) {
    ids.push_back(f.loop.CallAt(kNsPerMs + static_cast<TimeNs>(i % 1000), [&] { ++fired; }));
  }
  EXPECT_EQ(f.loop.pending_timers(), HostEventLoop::kMaxPendingTimers);
  bool refused_ran = false;
  EXPECT_THROW(f.loop.CallAt(0, [&] { refused_ran = true; }), std::runtime_error);
  EXPECT_EQ(f.loop.pending_timers(), HostEventLoop::kMaxPendingTimers);
  EXPECT_EQ(f.loop.queued_entries(), HostEventLoop::kMaxPendingTimers);
  // Cancelling one makes room for exactly one.
  EXPECT_TRUE(f.loop.Cancel(ids[123'456]));
  bool replacement_ran = false;
  EXPECT_NE(f.loop.CallAt(2 * kNsPerMs, [&] { replacement_ran = true; }), 0u);
  EXPECT_THROW(f.loop.CallAt(0, [&] { refused_ran = true; }), std::runtime_error);
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(fired, HostEventLoop::kMaxPendingTimers - 1);
  EXPECT_TRUE(replacement_ran);
  EXPECT_FALSE(refused_ran);
  EXPECT_EQ(f.loop.pending_timers(), 0u);
  EXPECT_EQ(f.loop.timers_fired(), HostEventLoop::kMaxPendingTimers);
}

TEST(HostEventLoopTest, EmptyCallbackThrows) {
  Fixture f(ClockConfig{});
  EXPECT_THROW(f.loop.CallAt(1, nullptr), std::invalid_argument);
  EXPECT_EQ(f.loop.pending_timers(), 0U);
}

// The fire times of 200 jittered timers.
std::vector<TimeNs> FireTimes(std::uint64_t seed) {
  Fixture f(
      ClockConfig{
          .drift_ppm = 33.0, .wakeup_latency_us_mean = 80.0, .wakeup_latency_us_std = 200.0},
      seed);
  std::vector<TimeNs> times;
  for (int i = 1; i <= 200; ++i) {
    f.loop.CallAt(i * kNsPerMs, [&] { times.push_back(f.simulator.now_ns()); });
  }
  f.simulator.RunUntil(kNsPerS);
  times.push_back(static_cast<TimeNs>(f.simulator.trace_hash()));
  return times;
}

TEST(HostEventLoopTest, DeterministicBySeed) {
  EXPECT_EQ(FireTimes(5), FireTimes(5));
  EXPECT_NE(FireTimes(5), FireTimes(6));
}

// Windows' timer resolution switching (coarse_tick_*): over 2000 s, periods of mean 2 s at the
// 15.625 ms tick for 10 % of the time. A timer re-armed 7.123 ms after each firing fires on the
// 1 ms tick in fine periods and waits up to 15.625 ms in coarse ones. The time spent in
// firings that waited over 1 ms (each firing counts the time since the previous one) is ~10 %
// of the run less the ~6 % of coarse waits under 1 ms: bounds 6-14 % (about 100 coarse
// periods, so the share's sd is ~1.3 points).
TEST(HostEventLoopTest, TheTickSwitchesBetweenFineAndCoarse) {
  Fixture f(ClockConfig{.timer_tick_us = 1000.0,
                        .coarse_timer_tick_us = 15625.0,
                        .coarse_tick_pct = 10.0,
                        .coarse_tick_period_s = 2.0});
  int fired = 0;
  TimeNs coarse_time = 0;
  TimeNs previous = 0;
  TimeNs max_delay = 0;
  std::function<void()> arm = [&] {
    const TimeNs deadline = f.simulator.now_ns() + 7 * kNsPerMs + 123 * kNsPerUs;
    f.loop.CallAt(deadline, [&, deadline] {
      const TimeNs now = f.simulator.now_ns();
      const TimeNs delay = now - deadline;
      max_delay = std::max(max_delay, delay);
      ++fired;
      if (delay > kNsPerMs) coarse_time += now - previous;
      previous = now;
      if (now < 2000 * kNsPerS) arm();
    });
  };
  arm();
  f.simulator.RunUntil(2001 * kNsPerS);
  ASSERT_GT(fired, 100000);
  const double coarse_pct =
      100.0 * static_cast<double>(coarse_time) / static_cast<double>(previous);
  RecordProperty("coarse_time_pct", std::to_string(coarse_pct));
  EXPECT_GT(coarse_pct, 6.0);
  EXPECT_LT(coarse_pct, 14.0);
  EXPECT_LE(max_delay, 15625 * kNsPerUs);
  EXPECT_GT(max_delay, 10 * kNsPerMs);
  // Without a coarse share: never beyond the 1 ms tick.
  Fixture fine(ClockConfig{.timer_tick_us = 1000.0});
  TimeNs fine_max = 0;
  for (int i = 0; i < 1000; ++i) {
    const TimeNs deadline = i * 7 * kNsPerMs + 123 * kNsPerUs;
    fine.loop.CallAt(deadline, [&, deadline] {
      fine_max = std::max(fine_max, fine.simulator.now_ns() - deadline);
    });
  }
  fine.simulator.RunUntil(8 * kNsPerS);
  EXPECT_LE(fine_max, kNsPerMs);
}

// BusyFor holds the loop: a timer due while it is busy fires when it is done; one due after it,
// on time.
TEST(HostEventLoopTest, ABusyLoopRunsNoTimer) {
  Fixture f(ClockConfig{});
  std::vector<TimeNs> fired;
  f.loop.CallAt(1 * kNsPerMs, [&] {
    fired.push_back(f.simulator.now_ns());
    f.loop.BusyFor(5 * kNsPerMs);  // until 6 ms
  });
  f.loop.CallAt(1 * kNsPerMs, [&] { fired.push_back(f.simulator.now_ns()); });  // same deadline
  f.loop.CallAt(3 * kNsPerMs, [&] { fired.push_back(f.simulator.now_ns()); });
  f.loop.CallAt(8 * kNsPerMs, [&] { fired.push_back(f.simulator.now_ns()); });
  f.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(fired, (std::vector<TimeNs>{kNsPerMs, 6 * kNsPerMs, 6 * kNsPerMs, 8 * kNsPerMs}));
  EXPECT_EQ(f.loop.busy_until_true_ns(), 6 * kNsPerMs);
}

}  // namespace
}  // namespace trigait::netsim
