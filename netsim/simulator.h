#pragma once
// The discrete-event core of netsim: one queue of callbacks on TRUE time (the simulation's
// ideal time, in ns), run one at a time in (time, insertion sequence) order. Everything else
// in netsim (host clocks, event loops, links) schedules its work here. Single-threaded and
// deterministic: the same schedule calls in the same order give the same run, which
// trace_hash() fingerprints (the FoundationDB / TigerBeetle "same seed, same trace" check).
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "core/clock.h"
#include "core/time.h"

namespace trigait::netsim {

/// A deterministic discrete-event simulator on true time. Not thread-safe; not copyable.
/// Objects that schedule callbacks capturing themselves must outlive the last Run* call that
/// could run those callbacks (destroying the Simulator with events pending is fine).
class Simulator {
 public:
  /// The most events that may be pending at once; ScheduleAt throws std::runtime_error beyond.
  static constexpr std::size_t kMaxPendingEvents = std::size_t{1} << 26;

  Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  /// The current true time in ns: the time of the event running now, or of the last one run
  /// (or the end of the last RunUntil). Starts at 0.
  core::TimeNs now_ns() const { return now_ns_; }

  /// Schedules `callback` to run at `true_time_ns`; a time in the past runs at now (after the
  /// events already scheduled for now). Events run in (time, insertion sequence) order.
  /// Throws std::invalid_argument on an empty callback, std::runtime_error if more than
  /// kMaxPendingEvents would be pending.
  void ScheduleAt(core::TimeNs true_time_ns, std::function<void()> callback);
  /// Schedules `callback` `delay_ns` after now (a negative delay means now).
  void ScheduleAfter(core::TimeNs delay_ns, std::function<void()> callback);

  /// Runs the next event (advancing now to its time). Returns false if none is pending.
  bool RunNext();
  /// Runs every event with time <= `true_end_ns`, including ones those events schedule, then
  /// sets now to `true_end_ns`. An end before now runs nothing and leaves now unchanged.
  void RunUntil(core::TimeNs true_end_ns);
  /// RunUntil(now + duration_ns).
  void RunFor(core::TimeNs duration_ns) { RunUntil(now_ns_ + duration_ns); }

  /// How many events have run so far.
  std::uint64_t events_run() const { return events_run_; }
  /// How many events are waiting.
  std::size_t pending_events() const { return heap_.size(); }
  /// The time of the next pending event, or nullopt if none.
  std::optional<core::TimeNs> next_event_time_ns() const;
  /// A 64-bit FNV-1a style hash over (time, sequence number) of every event run so far, in
  /// order: two runs with the same hash ran the same events at the same times.
  std::uint64_t trace_hash() const { return trace_hash_; }

  /// A core::Clock that reads now_ns() (true time), e.g. for ground truth and metrics.
  const core::Clock& true_clock() const { return true_clock_; }

 private:
  // A heap entry: small and trivially copyable, so sifting is cheap; the callback stays put in
  // callbacks_[slot] until it runs.
  struct Entry {
    core::TimeNs time_ns;
    std::uint64_t sequence;
    std::uint32_t slot;
  };
  class TrueClock final : public core::Clock {
   public:
    explicit TrueClock(const Simulator& simulator) : simulator_(simulator) {}
    core::TimeNs NowNs() const override { return simulator_.now_ns(); }

   private:
    const Simulator& simulator_;
  };

  core::TimeNs now_ns_ = 0;
  std::uint64_t next_sequence_ = 0;
  std::uint64_t events_run_ = 0;
  std::uint64_t trace_hash_;
  // Min-heap on (time, sequence), kept with std::push_heap/pop_heap.
  std::vector<Entry> heap_;
  // Callback storage and its free slots, reused so steady state allocates nothing but the
  // callbacks' own captures.
  std::vector<std::function<void()>> callbacks_;
  std::vector<std::uint32_t> free_slots_;
  TrueClock true_clock_;
};

}  // namespace trigait::netsim
