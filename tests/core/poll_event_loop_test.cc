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

// Real timers of a few ms: the loop itself waits (no sleeps in the tests). Every assertion holds
// whatever the scheduling delays of a loaded machine: deadlines whose order matters come from
// one clock read, and a timer that must not fire yet is added by a callback of the round that
// must return (or stop) before it, never fixed in real time ahead of it.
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
  // Deadlines from one clock read: their order does not depend on when this thread runs (with
  // CallAfter, a preemption between two calls could move the canceller behind c).
  const TimeNs t0 = loop.clock().NowNs();
  int fired_a = 0, fired_b = 0, fired_c = 0;
  const TimerId a = loop.CallAt(t0 + 2 * kMs, [&] { ++fired_a; });
  const TimerId b = loop.CallAt(t0 + 1 * kMs, [&] { ++fired_b; });
  TimerId c = 0;
  c = loop.CallAt(t0 + 3 * kMs, [&] { ++fired_c; });
  EXPECT_NE(a, 0u);
  EXPECT_TRUE(loop.Cancel(a));
  EXPECT_FALSE(loop.Cancel(a));      // Already cancelled.
  EXPECT_FALSE(loop.Cancel(12345));  // Unknown.
  // A timer cancelling another from its callback, and a callback cancelling itself (too late).
  loop.CallAt(t0 + 2 * kMs, [&] { EXPECT_TRUE(loop.Cancel(c)); });
  TimerId self = 0;
  self = loop.CallAt(t0 + 1 * kMs, [&] { EXPECT_FALSE(loop.Cancel(self)); });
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
  // One due in the same round as the stop (an equal deadline, whenever the thread runs) and one
  // in a later round (or the same one, if the thread was delayed 2 ms): neither fires.
  const TimeNs t0 = loop.clock().NowNs();
  int later = 0;
  loop.CallAt(t0 + 1 * kMs, [&] { loop.Stop(); });
  loop.CallAt(t0 + 1 * kMs, [&] { ++later; });
  loop.CallAt(t0 + 3 * kMs, [&] { ++later; });
  loop.Run();
  EXPECT_EQ(later, 0);
  EXPECT_EQ(loop.pending_timer_count(), 2u);
  loop.Run();  // The stop was consumed: this run continues.
  EXPECT_EQ(later, 2);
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
  // The timer after the deadline is added by the one at the deadline, so it is pending, not yet
  // due, in the round that must return, however late this thread runs (a timer fixed at
  // t0 + 500 ms fell due, and rightly fired, when the thread was delayed half a second). A
  // RunUntil that ran past its deadline would fire it 1 ms later.
  loop.CallAt(t0 + 4 * kMs, [&] {
    ++at_deadline;
    loop.CallAt(t0 + 5 * kMs, [&] { ++late; });
  });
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
// input first: it came before the loop could act on either. A slow input callback stands for
// the process not running: it writes the second input, only then adds a timer due after that
// write, and blocks past the timer's deadline, so the next round finds both ready whatever the
// scheduling delays. (With a timer callback in its place the poll that follows every round of
// timers would hand the input over anyway, and two timers fixed at +1 ms and +2 ms fell due
// together when the thread was delayed 2 ms: then the second rightly fired first, see below.)
TEST(PollEventLoopTest, InputWaitingGoesBeforeTimersThatFellDue) {
  PollEventLoop loop;
  int first[2], second[2];
  ASSERT_EQ(pipe2(first, O_NONBLOCK), 0);
  ASSERT_EQ(pipe2(second, O_NONBLOCK), 0);
  std::vector<std::string> order;
  auto drain = [](int fd) {
    char buffer[16];
    while (read(fd, buffer, sizeof(buffer)) > 0) {
    }
  };
  loop.WatchReadable(second[0], [&] {
    drain(second[0]);
    order.push_back("second input");
  });
  loop.WatchReadable(first[0], [&] {
    drain(first[0]);
    ASSERT_EQ(write(second[1], "y", 1), 1);
    const TimeNs deadline_ns = loop.clock().NowNs() + 1 * kMs;
    loop.CallAt(deadline_ns, [&] {
      order.push_back("timer");
      loop.Stop();
    });
    // Busy past the deadline: the loop's next clock read finds the timer due.
    while (loop.clock().NowNs() <= deadline_ns) {
    }
    order.push_back("first input");
  });
  ASSERT_EQ(write(first[1], "x", 1), 1);
  loop.Run();
  EXPECT_EQ(order, (std::vector<std::string>{"first input", "second input", "timer"}));
  for (const int fd : {first[0], first[1], second[0], second[1]}) close(fd);
}

// Timers due in the same round all fire before the input one of them wrote: the input came
// after their deadlines. Equal deadlines make them due together whenever the thread runs.
TEST(PollEventLoopTest, TimersDueTogetherFireBeforeInputWrittenDuringTheRound) {
  PollEventLoop loop;
  int fds[2];
  ASSERT_EQ(pipe2(fds, O_NONBLOCK), 0);
  std::vector<std::string> order;
  loop.WatchReadable(fds[0], [&] {
    char buffer[16];
    while (read(fds[0], buffer, sizeof(buffer)) > 0) {
    }
    order.push_back("input");
    loop.Unwatch(fds[0]);  // Nothing left: Run() returns.
  });
  const TimeNs deadline_ns = loop.clock().NowNs() + 1 * kMs;
  loop.CallAt(deadline_ns, [&] {
    ASSERT_EQ(write(fds[1], "x", 1), 1);
    order.push_back("first timer");
  });
  loop.CallAt(deadline_ns, [&] { order.push_back("second timer"); });
  loop.Run();
  EXPECT_EQ(order, (std::vector<std::string>{"first timer", "second timer", "input"}));
  close(fds[0]);
  close(fds[1]);
}

// A timer added by a timer callback waits for the next round, after the poll in between, even
// if its deadline has passed: I/O is not starved. (Deadline 0 is due at every clock read.)
TEST(PollEventLoopTest, TimersAddedByACallbackWaitForThePollOfTheNextRound) {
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
  loop.CallAfter(1 * kMs, [&] {
    ASSERT_EQ(write(fds[1], "x", 1), 1);
    loop.CallAt(0, [&] {
      order.push_back("added timer");
      loop.Unwatch(fds[0]);  // Nothing left: Run() returns.
    });
    order.push_back("timer");
  });
  loop.Run();
  EXPECT_EQ(order, (std::vector<std::string>{"timer", "input", "added timer"}));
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
  // The timer that would keep Run() going is added right after the signal, so it waits for
  // the next round, and the poll in between must see the signal: Run() returns with it
  // pending, however late this thread runs. (A timer fixed at +1000 ms, and a bound of 500 ms
  // on Run(), failed when the thread was delayed.) If the signal did not stop the loop, the
  // timer would fire 1 s later and Run() would then return with none left.
  int later = 0;
  loop.CallAfter(1 * kMs, [&] {
    std::raise(SIGTERM);
    loop.CallAfter(1000 * kMs, [&] { ++later; });
  });
  loop.Run();
  EXPECT_EQ(loop.stopped_by_signal(), SIGTERM);
  EXPECT_EQ(later, 0);
  EXPECT_EQ(loop.pending_timer_count(), 1u);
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
