#include "rig/schedule.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace trigait::rig {
namespace {

using core::kNsPerMs;

TEST(ScheduleTest, PaperScheduleIsSixtyMsWithFifteenMsSlots) {
  const Schedule s(ScheduleConfig{}, 3);
  EXPECT_EQ(s.slot_ns(), 15 * kNsPerMs);
  EXPECT_EQ(s.cycle_ns(), 60 * kNsPerMs);
  EXPECT_EQ(s.SlotStart(0, 0), 0);
  EXPECT_EQ(s.SlotStart(0, 1), 15 * kNsPerMs);
  EXPECT_EQ(s.SlotStart(2, 2), 2 * 60 * kNsPerMs + 30 * kNsPerMs);
  EXPECT_EQ(s.FusionTime(1), 60 * kNsPerMs + 45 * kNsPerMs);
  EXPECT_EQ(s.CaptureInstant(5), 300 * kNsPerMs);
}

TEST(ScheduleTest, FusionSlotsAndClientCountSetTheCycle) {
  const Schedule s(ScheduleConfig{5.0, 2}, 4);
  EXPECT_EQ(s.cycle_ns(), 30 * kNsPerMs);
  EXPECT_EQ(s.FusionTime(0), 20 * kNsPerMs);
  EXPECT_EQ(s.SlotStart(1, 3), 45 * kNsPerMs);
}

TEST(ScheduleTest, CycleAtIsFloorDivisionIncludingNegativeTimes) {
  const Schedule s(ScheduleConfig{}, 3);
  EXPECT_EQ(s.CycleAt(0), 0);
  EXPECT_EQ(s.CycleAt(60 * kNsPerMs - 1), 0);
  EXPECT_EQ(s.CycleAt(60 * kNsPerMs), 1);
  EXPECT_EQ(s.CycleAt(-1), -1);
  EXPECT_EQ(s.CycleAt(-60 * kNsPerMs), -1);
  EXPECT_EQ(s.CycleAt(-60 * kNsPerMs - 1), -2);
}

TEST(ScheduleTest, NextCycleForClientIsTheFirstSlotNotYetStarted) {
  const Schedule s(ScheduleConfig{}, 3);
  // Exactly at a slot start: that cycle; one ns later: the next.
  EXPECT_EQ(s.NextCycleForClient(15 * kNsPerMs, 1), 0);
  EXPECT_EQ(s.NextCycleForClient(15 * kNsPerMs + 1, 1), 1);
  EXPECT_EQ(s.NextCycleForClient(0, 0), 0);
  EXPECT_EQ(s.NextCycleForClient(1, 0), 1);
  EXPECT_EQ(s.NextCycleForClient(100 * kNsPerMs, 2), 2);  // slots at 30, 90, 150 ms
  for (core::TimeNs t = -200 * kNsPerMs; t < 200 * kNsPerMs; t += 777'777) {
    for (int i = 0; i < 3; ++i) {
      const std::int64_t n = s.NextCycleForClient(t, i);
      EXPECT_GE(s.SlotStart(n, i), t);
      EXPECT_LT(s.SlotStart(n - 1, i), t);
    }
    const std::int64_t f = s.NextFusionCycle(t);
    EXPECT_GE(s.FusionTime(f), t);
    EXPECT_LT(s.FusionTime(f - 1), t);
  }
}

TEST(ScheduleTest, SlotsOfOneCycleDoNotOverlapAndPrecedeFusion) {
  const Schedule s(ScheduleConfig{}, 3);
  for (std::int64_t n = -3; n < 3; ++n) {
    EXPECT_EQ(s.CaptureInstant(n), s.SlotStart(n, 0));
    for (int i = 0; i + 1 < 3; ++i)
      EXPECT_EQ(s.SlotStart(n, i + 1) - s.SlotStart(n, i), s.slot_ns());
    EXPECT_EQ(s.FusionTime(n) - s.SlotStart(n, 2), s.slot_ns());
    EXPECT_EQ(s.CycleAt(s.FusionTime(n)), n);
  }
}

TEST(ScheduleTest, RejectsImpossibleConfigurations) {
  EXPECT_THROW(Schedule(ScheduleConfig{0.0, 1}, 3), std::invalid_argument);
  EXPECT_THROW(Schedule(ScheduleConfig{-15.0, 1}, 3), std::invalid_argument);
  EXPECT_THROW(Schedule(ScheduleConfig{std::nan(""), 1}, 3), std::invalid_argument);
  EXPECT_THROW(Schedule(ScheduleConfig{15.0, -1}, 3), std::invalid_argument);
  EXPECT_THROW(Schedule(ScheduleConfig{15.0, 1001}, 3), std::invalid_argument);
  EXPECT_THROW(Schedule(ScheduleConfig{60001.0, 1}, 3), std::invalid_argument);
  EXPECT_THROW(Schedule(ScheduleConfig{15.0, 1}, 0), std::invalid_argument);
  EXPECT_THROW(Schedule(ScheduleConfig{15.0, 1}, 1001), std::invalid_argument);
  // The bounds themselves are accepted.
  EXPECT_NO_THROW(Schedule(ScheduleConfig{1e-3, 1000}, 1000));
  EXPECT_NO_THROW(Schedule(ScheduleConfig{60000.0, 0}, 1));
  // The message names the field and the value.
  try {
    Schedule(ScheduleConfig{15.0, -1}, 3);
    ADD_FAILURE() << "fusion_slots -1 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "schedule: 'fusion_slots' must be an integer between 0 and 1000, got -1");
  }
}

// Without a fusion slot (the paper's own 45 ms design) the cycle is the clients' slots and the
// server fuses a cycle at the start of the next.
TEST(ScheduleTest, NoFusionSlotFusesAtTheNextCycleStart) {
  const Schedule s(ScheduleConfig{15.0, 0}, 3);
  EXPECT_EQ(s.cycle_ns(), 45 * kNsPerMs);
  for (const std::int64_t n : {-2LL, 0LL, 7LL}) {
    EXPECT_EQ(s.FusionTime(n), s.CycleStart(n + 1));
    EXPECT_EQ(s.SlotStart(n, 2) + s.slot_ns(), s.FusionTime(n));
    EXPECT_EQ(s.NextFusionCycle(s.FusionTime(n)), n);
    EXPECT_EQ(s.NextFusionCycle(s.FusionTime(n) + 1), n + 1);
  }
}

TEST(ScheduleTest, FloorAndCeilDivision) {
  EXPECT_EQ(FloorDiv(7, 2), 3);
  EXPECT_EQ(FloorDiv(-7, 2), -4);
  EXPECT_EQ(CeilDiv(7, 2), 4);
  EXPECT_EQ(CeilDiv(-7, 2), -3);
  EXPECT_EQ(CeilDiv(6, 2), 3);
  EXPECT_EQ(FloorDiv(-6, 2), -3);
}

}  // namespace
}  // namespace trigait::rig
