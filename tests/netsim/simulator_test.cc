#include "netsim/simulator.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "core/random.h"

namespace trigait::netsim {
namespace {

TEST(SimulatorTest, RunsEventsInTimeThenInsertionOrder) {
  Simulator simulator;
  std::vector<std::string> order;
  simulator.ScheduleAt(30, [&] { order.push_back("c30"); });
  simulator.ScheduleAt(10, [&] { order.push_back("a10"); });
  simulator.ScheduleAt(20, [&] { order.push_back("b20-first"); });
  simulator.ScheduleAt(20, [&] { order.push_back("b20-second"); });
  simulator.ScheduleAt(10, [&] { order.push_back("a10-second"); });
  while (simulator.RunNext()) {
  }
  EXPECT_EQ(order,
            (std::vector<std::string>{"a10", "a10-second", "b20-first", "b20-second", "c30"}));
  EXPECT_EQ(simulator.events_run(), 5U);
  EXPECT_EQ(simulator.now_ns(), 30);
  EXPECT_FALSE(simulator.RunNext());
}

TEST(SimulatorTest, NowIsTheRunningEventsTime) {
  Simulator simulator;
  std::vector<core::TimeNs> seen;
  for (core::TimeNs t : {5, 1, 9})
    simulator.ScheduleAt(t, [&] { seen.push_back(simulator.now_ns()); });
  while (simulator.RunNext()) {
  }
  EXPECT_EQ(seen, (std::vector<core::TimeNs>{1, 5, 9}));
}

TEST(SimulatorTest, PastTimesRunAtNowAfterEventsAlreadyDue) {
  Simulator simulator;
  std::vector<std::string> order;
  simulator.ScheduleAt(100, [&] {
    // Scheduled "in the past" from inside an event: runs at 100, after the other 100 event.
    simulator.ScheduleAt(50,
                         [&] { order.push_back("past@" + std::to_string(simulator.now_ns())); });
    order.push_back("first");
  });
  simulator.ScheduleAt(100, [&] { order.push_back("second"); });
  simulator.RunUntil(1000);
  EXPECT_EQ(order, (std::vector<std::string>{"first", "second", "past@100"}));
}

TEST(SimulatorTest, RunUntilRunsEventsUpToAndIncludingTheEnd) {
  Simulator simulator;
  int ran = 0;
  simulator.ScheduleAt(10, [&] { ++ran; });
  simulator.ScheduleAt(20, [&] { ++ran; });
  simulator.ScheduleAt(21, [&] { ++ran; });
  simulator.RunUntil(20);
  EXPECT_EQ(ran, 2);
  EXPECT_EQ(simulator.now_ns(), 20);
  EXPECT_EQ(simulator.pending_events(), 1U);
  ASSERT_TRUE(simulator.next_event_time_ns().has_value());
  EXPECT_EQ(*simulator.next_event_time_ns(), 21);
}

TEST(SimulatorTest, RunUntilSetsNowToTheEndEvenWithoutEvents) {
  Simulator simulator;
  simulator.RunUntil(12345);
  EXPECT_EQ(simulator.now_ns(), 12345);
  EXPECT_EQ(simulator.true_clock().NowNs(), 12345);
  // An end in the past runs nothing and does not move time back.
  simulator.RunUntil(100);
  EXPECT_EQ(simulator.now_ns(), 12345);
  simulator.RunFor(5);
  EXPECT_EQ(simulator.now_ns(), 12350);
}

TEST(SimulatorTest, RunUntilRunsEventsScheduledByEventsWithinTheWindow) {
  Simulator simulator;
  int chain = 0;
  std::function<void()> step = [&] {
    ++chain;
    simulator.ScheduleAfter(10, step);
  };
  simulator.ScheduleAt(0, step);
  simulator.RunUntil(95);  // runs at 0, 10, ..., 90
  EXPECT_EQ(chain, 10);
  EXPECT_EQ(simulator.next_event_time_ns().value_or(-1), 100);
}

TEST(SimulatorTest, NegativeDelaysAndPastTimesRunAtNow) {
  Simulator simulator;
  simulator.RunUntil(1000);
  std::vector<core::TimeNs> seen;
  simulator.ScheduleAfter(-50, [&] { seen.push_back(simulator.now_ns()); });
  simulator.ScheduleAt(10, [&] { seen.push_back(simulator.now_ns()); });
  simulator.ScheduleAfter(0, [&] { seen.push_back(simulator.now_ns()); });
  EXPECT_EQ(simulator.next_event_time_ns().value_or(-1), 1000);
  EXPECT_EQ(simulator.pending_events(), 3u);
  simulator.RunUntil(1000);
  EXPECT_EQ(seen, (std::vector<core::TimeNs>{1000, 1000, 1000}));
  EXPECT_EQ(simulator.events_run(), 3u);
  EXPECT_EQ(simulator.pending_events(), 0u);
  EXPECT_FALSE(simulator.next_event_time_ns().has_value());
}

TEST(SimulatorTest, RunForAdvancesFromNowAndRunsTheWindow) {
  Simulator simulator;
  int ran = 0;
  simulator.ScheduleAt(150, [&] { ++ran; });
  simulator.ScheduleAt(250, [&] { ++ran; });
  simulator.RunFor(100);
  EXPECT_EQ(ran, 0);
  simulator.RunFor(100);  // 100..200: the event at 150
  EXPECT_EQ(ran, 1);
  EXPECT_EQ(simulator.now_ns(), 200);
  simulator.RunFor(-50);  // an end in the past: nothing, now stays
  EXPECT_EQ(simulator.now_ns(), 200);
  EXPECT_EQ(ran, 1);
}

TEST(SimulatorTest, TraceHashIsFnv1aOverTimeAndSequenceBytes) {
  // The documented fingerprint: FNV-1a 64 over each event's time, then its insertion sequence,
  // 8 bytes each, least significant first. Events at 300 (sequence 0) and 5 (sequence 1).
  Simulator simulator;
  simulator.ScheduleAt(300, [] {});
  simulator.ScheduleAt(5, [] {});  // sequence 1, runs first
  simulator.RunUntil(1000);
  std::string bytes;
  for (const std::uint64_t word :
       {std::uint64_t{5}, std::uint64_t{1}, std::uint64_t{300}, std::uint64_t{0}}) {
    for (int byte = 0; byte < 8; ++byte)
      bytes.push_back(static_cast<char>((word >> (8 * byte)) & 0xff));
  }
  EXPECT_EQ(simulator.trace_hash(), core::Fnv1a64(bytes));
  // Before any event: the FNV offset basis.
  EXPECT_EQ(Simulator().trace_hash(), core::Fnv1a64(""));
}

TEST(SimulatorTest, EmptyCallbackIsRejected) {
  Simulator simulator;
  EXPECT_THROW(simulator.ScheduleAt(1, nullptr), std::invalid_argument);
  EXPECT_EQ(simulator.pending_events(), 0U);
}

// Same schedule -> same hash; a different time or order -> a different one.
std::uint64_t HashOf(const std::vector<core::TimeNs>& times) {
  Simulator simulator;
  for (core::TimeNs t : times) simulator.ScheduleAt(t, [] {});
  simulator.RunUntil(1'000'000);
  return simulator.trace_hash();
}

TEST(SimulatorTest, TraceHashIdentifiesTheRun) {
  EXPECT_EQ(HashOf({1, 2, 3}), HashOf({1, 2, 3}));
  EXPECT_NE(HashOf({1, 2, 3}), HashOf({1, 2, 4}));
  // Same times, other insertion order: the sequence numbers run in another order.
  EXPECT_NE(HashOf({1, 2, 3}), HashOf({2, 1, 3}));
  EXPECT_NE(HashOf({1, 2, 3}), HashOf({1, 2}));
  EXPECT_NE(Simulator().trace_hash(), HashOf({1}));
}

TEST(SimulatorTest, SlotsAreReusedAcrossManyEvents) {
  // A long chain keeps only one event pending at a time.
  Simulator simulator;
  std::uint64_t count = 0;
  std::function<void()> step = [&] {
    if (++count < 100'000) simulator.ScheduleAfter(1, step);
  };
  simulator.ScheduleAt(0, step);
  simulator.RunUntil(1'000'000);
  EXPECT_EQ(count, 100'000U);
  EXPECT_EQ(simulator.events_run(), 100'000U);
  EXPECT_EQ(simulator.pending_events(), 0U);
}

}  // namespace
}  // namespace trigait::netsim
