#include "rig/schedule.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace trigait::rig {

std::int64_t FloorDiv(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

std::int64_t CeilDiv(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && a > 0) ? q + 1 : q;
}

core::ConfigProblems ScheduleConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("slot_ms", slot_ms, 1e-3, 60000.0).IntRange("fusion_slots", fusion_slots, 0, 1000);
  return check.problems();
}

Schedule::Schedule(ScheduleConfig config, int client_count) {
  // Validate the configuration and the number of clients sharing it.
  core::ThrowIfInvalid("schedule", config.Problems());
  if (client_count < 1 || client_count > 1000) {
    throw std::invalid_argument("schedule: client_count must be in [1, 1000], got " +
                                std::to_string(client_count));
  }
  slot_ns_ = core::MsToNs(config.slot_ms);
  client_count_ = client_count;
  fusion_slots_ = config.fusion_slots;
  cycle_ns_ = slot_ns_ * (client_count + config.fusion_slots);
}

core::TimeNs Schedule::SlotStart(std::int64_t cycle, int client_index) const {
  return CycleStart(cycle) + client_index * slot_ns_;
}

core::TimeNs Schedule::FusionTime(std::int64_t cycle) const {
  return CycleStart(cycle) + client_count_ * slot_ns_;
}

std::int64_t Schedule::CycleAt(core::TimeNs synced_ns) const {
  return FloorDiv(synced_ns, cycle_ns_);
}

std::int64_t Schedule::NextCycleForClient(core::TimeNs synced_now_ns, int client_index) const {
  // Smallest n with n*T + i*slot >= now.
  return CeilDiv(synced_now_ns - client_index * slot_ns_, cycle_ns_);
}

std::int64_t Schedule::NextFusionCycle(core::TimeNs synced_now_ns) const {
  return CeilDiv(synced_now_ns - client_count_ * slot_ns_, cycle_ns_);
}

}  // namespace trigait::rig
