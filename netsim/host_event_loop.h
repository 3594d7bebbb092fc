#pragma once
// One simulated host's event loop: core::EventLoop timers on the host's clock, driven by the
// simulator. It behaves like a real single-threaded poll() loop: it sleeps until the earliest
// timer is due, wakes up late by a sampled latency, then runs every timer that is due in
// (deadline, insertion) order before sleeping again.
//   earliest true wake = first true time at which clock.NowNs() >= ceil_tick(deadline)
//   actual true wake   = earliest + latency (+ stall with probability stall_pct / 100),
//   latency ~ LogNormal(wakeup_latency_us_mean, _std), stall ~ LogNormal(stall_ms_mean, _std)
// Latency is only added when the loop has to sleep: a timer that is already due when it is
// added (a deadline in the past) runs at the current true time, after events already queued.
// The tick is timer_tick_us, or coarse_timer_tick_us while the host is in a coarse period (a
// two-state process with exponential periods: coarse ones of mean coarse_tick_period_s, fine
// ones of mean coarse_tick_period_s (100 - pct) / pct), read when the timer is armed. BusyFor
// holds the loop (its timers, and with receive_stamp_in_loop its datagrams) until it is done.
#include <cstdint>
#include <functional>
#include <vector>

#include "core/event_loop.h"
#include "core/random.h"
#include "netsim/host_clock.h"
#include "netsim/lognormal.h"

namespace trigait::netsim {

class Simulator;

/// core::EventLoop on a HostClock. Never fires a timer early (the callback always sees
/// clock().NowNs() >= its deadline). Timer callbacks may add and cancel timers and send
/// datagrams. Thread: the simulator's.
class HostEventLoop final : public core::EventLoop {
 public:
  /// The most timers that may be pending at once; CallAt throws std::runtime_error beyond.
  static constexpr std::size_t kMaxPendingTimers = 1'000'000;
  /// The most timer callbacks one wake-up runs; the rest run in a new event at the same true
  /// time, so a callback that keeps adding due timers cannot stall a single event forever.
  static constexpr int kMaxTimersPerWakeup = 10'000;

  /// `simulator` and `clock` must outlive the loop; the wake-up latency and timer tick come
  /// from clock.config(); `wakeup_rng` is this loop's own random stream.
  HostEventLoop(Simulator& simulator, const HostClock& clock, core::Rng wakeup_rng);
  HostEventLoop(const HostEventLoop&) = delete;
  HostEventLoop& operator=(const HostEventLoop&) = delete;

  const core::Clock& clock() const override { return clock_; }
  core::TimerId CallAt(core::TimeNs deadline_ns, std::function<void()> callback) override;
  bool Cancel(core::TimerId timer_id) override;

  /// Tells the loop its clock was just stepped by `step_ns` (0: its rate changed). Pending
  /// timers keep their true-time wake-ups, as OS timers on a monotonic base do when the wall
  /// clock is set (Linux's CLOCK_MONOTONIC timers ignore settimeofday): their deadlines move
  /// by the step, so after a backward step a timer's callback may see a clock reading before
  /// the deadline it asked for. Then the loop re-arms on the clock's new model.
  void OnClockChanged(core::TimeNs step_ns);
  /// Occupies the loop for `duration_ns` of true time from now (work that blocks it, e.g. a
  /// synchronous file write): no timer runs before it ends.
  void BusyFor(core::TimeNs duration_ns);
  /// The true time the loop is busy until (<= now: not busy).
  core::TimeNs busy_until_true_ns() const { return busy_until_true_ns_; }
  /// Whether the tick is the coarse one at true time `true_ns` (advances the tick process; times
  /// must not decrease).
  bool CoarseTickAt(core::TimeNs true_ns);

  /// Timers added and not yet fired or cancelled.
  std::size_t pending_timers() const { return pending_count_; }
  /// Timer callbacks run so far.
  std::uint64_t timers_fired() const { return timers_fired_; }
  /// Entries in the timer heap, cancelled ones not yet cleaned up included (bounded to about
  /// 4 x pending_timers() + 1024).
  std::size_t queued_entries() const { return heap_.size(); }

 private:
  // A queued timer; `id` tells whether the slot still holds this timer (else: cancelled).
  struct Entry {
    core::TimeNs deadline_ns;
    std::uint64_t sequence;
    core::TimerId id;
  };
  struct Slot {
    core::TimerId id = 0;  // 0 = free
    std::uint32_t generation = 0;
    std::function<void()> callback;
  };

  void DropStaleTop();
  void CompactIfMostlyStale();
  void Arm();
  void OnWakeup(std::uint64_t wake_generation);
  core::TimeNs SampleLatencyNs();

  Simulator& simulator_;
  const HostClock& clock_;
  core::Rng wakeup_rng_;
  LogNormal latency_us_;
  double stall_probability_;
  LogNormal stall_ms_;
  core::TimeNs tick_ns_;  // 0 = no tick
  // The coarse-tick process: its tick, the mean period lengths, the current state's end.
  core::TimeNs coarse_tick_ns_ = 0;
  double coarse_mean_s_ = 0.0;
  double fine_mean_s_ = 0.0;
  core::Rng tick_rng_;
  bool coarse_ = false;
  core::TimeNs tick_state_end_true_ns_ = 0;
  core::TimeNs busy_until_true_ns_ = 0;
  // Timers: a min-heap on (deadline, sequence) plus slots holding the callbacks. A TimerId is
  // (generation << 32) | slot, with generation >= 1, so ids are never 0 and a reused slot
  // never matches an old id.
  std::vector<Entry> heap_;
  std::vector<Slot> slots_;
  std::vector<std::uint32_t> free_slots_;
  std::uint64_t next_sequence_ = 0;
  std::size_t pending_count_ = 0;
  std::uint64_t timers_fired_ = 0;
  // The wake-up scheduled in the simulator: valid while armed_; a wake-up event whose
  // generation is not wake_generation_ is stale and does nothing.
  bool armed_ = false;
  core::TimeNs armed_true_ns_ = 0;
  std::uint64_t wake_generation_ = 0;
  bool running_timers_ = false;
};

}  // namespace trigait::netsim
