#pragma once
// The paper's time schedule (Yang et al., "Time schedule"): the synchronized timeline (the
// server's clock) is cut into slots of slot_ms; a cycle is one send slot per client, in sensor
// order, followed by fusion_slots slots in which the server trilaterates (paper: 3 clients + 1
// fusion slot of 15 ms = 60 ms; with fusion_slots 0 the server fuses cycle n at the start of
// cycle n + 1, the paper's own 45 ms design of 3 slots). Cycle n starts at n * cycle_ns; every
// client captures at the cycle start, client i sends in [n*T + i*slot, n*T + (i+1)*slot), the
// server fuses at n*T + client_count*slot.
#include <cstdint>

#include "core/config_check.h"
#include "core/time.h"

namespace trigait::rig {

/// The schedule's timing. Plain configuration, every field defaulted.
struct ScheduleConfig {
  /// Length of one slot, milliseconds (paper: 15 ms; 5 ms was not reachable on Windows).
  double slot_ms = 15.0;
  /// Slots per cycle reserved for the server's fusion (paper: 1). 0: the server fuses a cycle
  /// when the next one starts, right after the last client's slot.
  int fusion_slots = 1;

  /// A slot of 1 us to 1 min, 0-1000 fusion slots.
  core::ConfigProblems Problems() const;
};

/// Slot arithmetic on the synchronized clock. Immutable and cheap to copy.
class Schedule {
 public:
  /// Throws std::invalid_argument for a configuration with Problems() or a client_count outside
  /// [1, 1000] (the message names the field).
  Schedule(ScheduleConfig config, int client_count);

  /// Length of one slot, nanoseconds.
  core::TimeNs slot_ns() const { return slot_ns_; }
  /// Length of one cycle (client_count + fusion_slots slots), nanoseconds.
  core::TimeNs cycle_ns() const { return cycle_ns_; }
  int client_count() const { return client_count_; }

  /// Start of cycle `cycle`, synchronized clock: cycle * cycle_ns.
  core::TimeNs CycleStart(std::int64_t cycle) const { return cycle * cycle_ns_; }
  /// Start of client `client_index`'s send slot in `cycle`: cycle * T + client_index * slot.
  core::TimeNs SlotStart(std::int64_t cycle, int client_index) const;
  /// When the server fuses `cycle`: the start of the first fusion slot.
  core::TimeNs FusionTime(std::int64_t cycle) const;
  /// The cycle the synchronized time `synced_ns` falls in (floor division; negative times give
  /// negative cycles).
  std::int64_t CycleAt(core::TimeNs synced_ns) const;
  /// The first cycle whose send slot for `client_index` starts at or after `synced_now_ns`.
  std::int64_t NextCycleForClient(core::TimeNs synced_now_ns, int client_index) const;
  /// The first cycle whose fusion time is at or after `synced_now_ns`.
  std::int64_t NextFusionCycle(core::TimeNs synced_now_ns) const;
  /// The instant every sensor's frame of `cycle` is taken at: the cycle start.
  core::TimeNs CaptureInstant(std::int64_t cycle) const { return CycleStart(cycle); }

 private:
  core::TimeNs slot_ns_ = 0;
  core::TimeNs cycle_ns_ = 0;
  int client_count_ = 0;
  int fusion_slots_ = 0;
};

/// Floor division of a by a positive b.
std::int64_t FloorDiv(std::int64_t a, std::int64_t b);
/// Ceiling division of a by a positive b.
std::int64_t CeilDiv(std::int64_t a, std::int64_t b);

}  // namespace trigait::rig
