#include "core/event_loop.h"

#include <gtest/gtest.h>

#include <vector>

namespace trigait::core {
namespace {

// A clock set by hand.
class ManualClock final : public Clock {
 public:
  TimeNs NowNs() const override { return now_ns; }
  TimeNs now_ns = 0;
};

// Records what CallAt was asked; fires nothing.
class RecordingLoop final : public EventLoop {
 public:
  const Clock& clock() const override { return manual_clock; }
  TimerId CallAt(TimeNs deadline_ns, std::function<void()> callback) override {
    deadlines_ns.push_back(deadline_ns);
    callbacks.push_back(std::move(callback));
    return static_cast<TimerId>(callbacks.size());
  }
  bool Cancel(TimerId) override { return false; }

  ManualClock manual_clock;
  std::vector<TimeNs> deadlines_ns;
  std::vector<std::function<void()>> callbacks;
};

TEST(EventLoopTest, CallAfterIsCallAtNowPlusTheDelayOnTheLoopsClock) {
  RecordingLoop loop;
  loop.manual_clock.now_ns = 1'000'000'007;
  int called = 0;
  const TimerId id = loop.CallAfter(15 * kNsPerMs, [&] { ++called; });
  loop.manual_clock.now_ns = -3 * kNsPerS;  // another reading: the deadline follows it
  loop.CallAfter(0, [&] { called += 10; });
  loop.CallAfter(-kNsPerMs, [&] { called += 100; });
  EXPECT_EQ(id, 1u);
  EXPECT_EQ(loop.deadlines_ns,
            (std::vector<TimeNs>{1'015'000'007, -3 * kNsPerS, -3 * kNsPerS - kNsPerMs}));
  // The callbacks handed over are the ones given.
  ASSERT_EQ(loop.callbacks.size(), 3u);
  for (const auto& callback : loop.callbacks) callback();
  EXPECT_EQ(called, 111);
}

}  // namespace
}  // namespace trigait::core
