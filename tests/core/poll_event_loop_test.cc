#include "core/os/poll_event_loop.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <stdexcept>
#include <string>
#include <vector>

namespace trigait::core::os {
namespace {

// Real timers of a few ms: the loop itself waits (no sleeps in the tests).
constexpr TimeNs kMs = kNsPerMs;

TEST(PollEventLoopTest, TimersFireInDeadlineThenInsertionOrderAndNeverEarly) {
  PollEventLoop loop;
  const TimeNs t0 = loop.clock().NowNs();
  std::vector<std::string> fired;
  std::vector<TimeNs> lateness;
  auto add = [&](TimeNs at, std::string name) {
    loop.CallAt(t0 + at, [&, at, name] {
      fired.push_back(name);
      lateness.push_back(loop.clock().NowNs() - (t0 + at));
    });
  };
  add(3 * kMs, "a");
  add(1 * kMs, "b");
  add(1 * kMs, "c");
  add(2 * kMs, "d");
  add(1 * kMs, "e");
  EXPECT_EQ(loop.pending_timer_count(), 5u);
  loop.Run();  // Returns once no timer and no fd is left.
  EXPECT_EQ(fired, (std::vector<std::string>{"b", "c", "e", "d", "a"}));
  for (const TimeNs late : lateness) EXPECT_GE(late, 0);
  EXPECT_EQ(loop.pending_timer_count(), 0u);
}

TEST(PollEventLoopTest, ManyEqualDeadlinesKeepInsertionOrder) {
  PollEventLoop loop;
  const TimeNs at = loop.clock().NowNs() + kMs;
  std::vector<int> order;
  for (int i = 0; i < 200; ++i) loop.CallAt(at, [&order, i] { order.push_back(i); });
  loop.Run();
  ASSERT_EQ(order.size(), 200u);
  for (int i = 0; i < 200; ++i) EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
}

TEST(PollEventLoopTest, CancelSemantics) {
  PollEventLoop loop;
  int fired_a = 0, fired_b = 0, fired_c = 0;
  const TimerId a = loop.CallAfter(2 * kMs, [&] { ++fired_a; });
  const TimerId b = loop.CallAfter(1 * kMs, [&] { ++fired_b; });
  TimerId c = 0;
  c = loop.CallAfter(3 * kMs, [&] { ++fired_c; });
  EXPECT_NE(a, 0u);
  EXPECT_TRUE(loop.Cancel(a));
  EXPECT_FALSE(loop.Cancel(a));      // Already cancelled.
  EXPECT_FALSE(loop.Cancel(12345));  // Unknown.
  // A timer cancelling another from its callback, and a callback cancelling itself (too late).
  loop.CallAfter(2 * kMs, [&] { EXPECT_TRUE(loop.Cancel(c)); });
  TimerId self = 0;
  self = loop.CallAfter(1 * kMs, [&] { EXPECT_FALSE(loop.Cancel(self)); });
  loop.Run();
  EXPECT_EQ(fired_a, 0);
  EXPECT_EQ(fired_b, 1);
  EXPECT_EQ(fired_c, 0);
  EXPECT_FALSE(loop.Cancel(b));  // Already fired.
}

TEST(PollEventLoopTest, CompactsManyCancelledTimers) {
  PollEventLoop loop;
  const TimeNs t0 = loop.clock().NowNs();
  std::vector<TimerId> ids;
  std::vector<int> fired;
  for (int i = 0; i < 1000; ++i) {
    ids.push_back(loop.CallAt(t0 + kMs + i, [&fired, i] { fired.push_back(i); }));
  }
  for (int i = 0; i < 1000; ++i) {
    if (i % 10 != 0) {
      EXPECT_TRUE(loop.Cancel(ids[static_cast<std::size_t>(i)]));
    }
  }
  EXPECT_EQ(loop.pending_timer_count(), 100u);
  loop.Run();
  ASSERT_EQ(fired.size(), 100u);
  for (std::size_t k = 0; k < fired.size(); ++k) EXPECT_EQ(fired[k], static_cast<int>(k) * 10);
}

TEST(PollEventLoopTest, PastDeadlineFiresAtOnceAndCallAfterUsesTheClock) {
  PollEventLoop loop(SteadyClock(1000 * kNsPerS, 50.0));
  bool fired = false;
  loop.CallAt(0, [&] { fired = true; });
  const TimeNs start = loop.clock().NowNs();
  TimeNs fired_after_at = 0;
  loop.CallAfter(2 * kMs, [&] { fired_after_at = loop.clock().NowNs(); });
  loop.Run();
  EXPECT_TRUE(fired);
  EXPECT_GE(fired_after_at - start, 2 * kMs);
}

TEST(PollEventLoopTest, StopFromCallbackLeavesLaterTimersPending) {
  PollEventLoop loop;
  int later = 0;
  loop.CallAfter(1 * kMs, [&] { loop.Stop(); });
  loop.CallAfter(3 * kMs, [&] { ++later; });
  loop.Run();
  EXPECT_EQ(later, 0);
  EXPECT_EQ(loop.pending_timer_count(), 1u);
  loop.Run();  // The stop was consumed: this run continues.
  EXPECT_EQ(later, 1);
}

TEST(PollEventLoopTest, StopBeforeRunReturnsAtOnce) {
  PollEventLoop loop;
  int fired = 0;
  loop.CallAfter(0, [&] { ++fired; });
  loop.Stop();
  loop.Run();
  EXPECT_EQ(fired, 0);
  loop.Run();
  EXPECT_EQ(fired, 1);
}

TEST(PollEventLoopTest, RunUntilReturnsAtTheDeadlineAfterTimersDueBy) {
  PollEventLoop loop;
  const TimeNs t0 = loop.clock().NowNs();
  int early = 0, at_deadline = 0, late = 0;
  loop.CallAt(t0 + 1 * kMs, [&] { ++early; });
  loop.CallAt(t0 + 4 * kMs, [&] { ++at_deadline; });
  loop.CallAt(t0 + 500 * kMs, [&] { ++late; });
  loop.RunUntil(t0 + 4 * kMs);
  EXPECT_GE(loop.clock().NowNs(), t0 + 4 * kMs);
  EXPECT_EQ(early, 1);
  EXPECT_EQ(at_deadline, 1);
  EXPECT_EQ(late, 0);
  EXPECT_EQ(loop.pending_timer_count(), 1u);
  // With nothing due it still waits for the deadline.
  PollEventLoop idle;
  const TimeNs deadline = idle.clock().NowNs() + 3 * kMs;
  idle.RunUntil(deadline);
  EXPECT_GE(idle.clock().NowNs(), deadline);
  // A passed deadline only runs due timers.
  int due = 0;
  idle.CallAt(0, [&] { ++due; });
  idle.RunUntil(0);
  EXPECT_EQ(due, 1);
}

TEST(PollEventLoopTest, WatchReadableDispatchesAndUnwatches) {
  PollEventLoop loop;
  int fds[2];
  ASSERT_EQ(pipe2(fds, O_NONBLOCK), 0);
  std::string got;
  loop.WatchReadable(fds[0], [&] {
    char buffer[16];
    const ssize_t n = read(fds[0], buffer, sizeof(buffer));
    if (n > 0) got.append(buffer, static_cast<std::size_t>(n));
    if (got == "hello") {
      EXPECT_TRUE(loop.Unwatch(fds[0]));  // Unwatch from inside.
    }
  });
  EXPECT_EQ(loop.watched_fd_count(), 1u);
  loop.CallAfter(1 * kMs, [&] { ASSERT_EQ(write(fds[1], "hel", 3), 3); });
  loop.CallAfter(3 * kMs, [&] { ASSERT_EQ(write(fds[1], "lo", 2), 2); });
  loop.Run();  // Ends when the watch is gone and no timer is left.
  EXPECT_EQ(got, "hello");
  EXPECT_EQ(loop.watched_fd_count(), 0u);
  EXPECT_FALSE(loop.Unwatch(fds[0]));
  close(fds[0]);
  close(fds[1]);
  EXPECT_THROW(loop.WatchReadable(-1, [] {}), std::invalid_argument);
  EXPECT_THROW(loop.WatchReadable(0, nullptr), std::invalid_argument);
}

// A process that was not running when both a timer fell due and input arrived handles the
// input first: it came before the loop could act on either.
TEST(PollEventLoopTest, InputWaitingGoesBeforeTimersThatFellDue) {
  PollEventLoop loop;
  int fds[2];
  ASSERT_EQ(pipe2(fds, O_NONBLOCK), 0);
  std::vector<std::string> order;
  loop.WatchReadable(fds[0], [&] {
    char buffer[16];
    while (read(fds[0], buffer, sizeof(buffer)) > 0) {
    }
    order.push_back("input");
  });
  // A callback that blocks the loop past the next timer's deadline, with input arriving then.
  loop.CallAfter(1 * kMs, [&] {
    ASSERT_EQ(write(fds[1], "x", 1), 1);
    const TimeNs busy_until_ns = loop.clock().NowNs() + 3 * kMs;
    while (loop.clock().NowNs() < busy_until_ns) {
    }
    order.push_back("first timer");
  });
  loop.CallAfter(2 * kMs, [&] {
    order.push_back("second timer");
    loop.Stop();
  });
  loop.Run();
  EXPECT_EQ(order, (std::vector<std::string>{"first timer", "input", "second timer"}));
  close(fds[0]);
  close(fds[1]);
}

TEST(PollEventLoopTest, ClosedWatchedFdIsDroppedNotSpunOn) {
  PollEventLoop loop;
  int fds[2];
  ASSERT_EQ(pipe2(fds, O_NONBLOCK), 0);
  int calls = 0;
  loop.WatchReadable(fds[0], [&] { ++calls; });
  close(fds[0]);
  close(fds[1]);
  loop.Run();
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(loop.invalid_fd_count(), 1u);
  EXPECT_EQ(loop.watched_fd_count(), 0u);
}

TEST(PollEventLoopTest, SignalStopsTheLoopAndOnlyOneLoopOwnsSignals) {
  PollEventLoop loop;
  loop.EnableSignalStop();
  loop.EnableSignalStop();  // Idempotent.
  PollEventLoop other;
  EXPECT_THROW(other.EnableSignalStop(), std::runtime_error);
  int later = 0;
  loop.CallAfter(1 * kMs, [] { std::raise(SIGTERM); });
  loop.CallAfter(1000 * kMs, [&] { ++later; });
  const TimeNs start = loop.clock().NowNs();
  loop.Run();
  EXPECT_EQ(loop.stopped_by_signal(), SIGTERM);
  EXPECT_EQ(later, 0);
  EXPECT_LT(loop.clock().NowNs() - start, 500 * kMs);
}

TEST(PollEventLoopTest, SignalOwnershipIsReleasedByTheDestructor) {
  {
    PollEventLoop first;
    first.EnableSignalStop();
  }
  PollEventLoop second;
  EXPECT_NO_THROW(second.EnableSignalStop());
  second.CallAfter(1 * kMs, [] { std::raise(SIGINT); });
  second.Run();
  EXPECT_EQ(second.stopped_by_signal(), SIGINT);
}

}  // namespace
}  // namespace trigait::core::os
