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
  EXPECT_THROW(Schedule(ScheduleConfig{15.0, 0}, 3), std::invalid_argument);
  EXPECT_THROW(Schedule(ScheduleConfig{15.0, 1}, 0), std::invalid_argument);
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
