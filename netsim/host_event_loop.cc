#include "netsim/host_event_loop.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "netsim/simulator.h"

namespace trigait::netsim {
namespace {

// Heap order: "a fires after b" (min-heap on deadline, then insertion).
struct FiresAfter {
  template <typename Entry>
  bool operator()(const Entry& a, const Entry& b) const {
    if (a.deadline_ns != b.deadline_ns) return a.deadline_ns > b.deadline_ns;
    return a.sequence > b.sequence;
  }
};

core::TimeNs SaturatingAdd(core::TimeNs a, core::TimeNs b) {
  if (b > 0 && a > std::numeric_limits<core::TimeNs>::max() - b) {
    return std::numeric_limits<core::TimeNs>::max();
  }
  return a + b;
}

}  // namespace

HostEventLoop::HostEventLoop(Simulator& simulator, const HostClock& clock, core::Rng wakeup_rng)
    : simulator_(simulator),
      clock_(clock),
      wakeup_rng_(wakeup_rng),
      latency_us_(LogNormal::FromMeanStd(clock.config().wakeup_latency_us_mean,
                                         clock.config().wakeup_latency_us_std)),
      stall_probability_(clock.config().stall_pct * 0.01),
      stall_ms_(LogNormal::FromMeanStd(clock.config().stall_ms_mean, clock.config().stall_ms_std)),
      tick_ns_(std::llround(clock.config().timer_tick_us * 1e3)),
      // Its own stream (a copy's draw: the wake-up stream is not advanced, so hosts without
      // coarse ticks keep their sequences).
      tick_rng_([&wakeup_rng] {
        core::Rng copy = wakeup_rng;
        return copy.NextU64() ^ 0x7469636b5f726e67ULL;
      }()) {
  const ClockConfig& c = clock.config();
  if (c.coarse_tick_pct > 0.0) {
    coarse_tick_ns_ = std::llround(c.coarse_timer_tick_us * 1e3);
    coarse_mean_s_ = c.coarse_tick_period_s;
    fine_mean_s_ = c.coarse_tick_pct >= 100.0
                       ? 0.0
                       : c.coarse_tick_period_s * (100.0 - c.coarse_tick_pct) / c.coarse_tick_pct;
    // The first state drawn by its share, then its remaining length.
    coarse_ = tick_rng_.Uniform01() * 100.0 < c.coarse_tick_pct;
    const double mean_s = coarse_ ? coarse_mean_s_ : fine_mean_s_;
    tick_state_end_true_ns_ = std::llround(-std::log(1.0 - tick_rng_.Uniform01()) * mean_s * 1e9);
  }
}

bool HostEventLoop::CoarseTickAt(core::TimeNs true_ns) {
  if (coarse_tick_ns_ == 0) return false;
  if (fine_mean_s_ == 0.0) return true;  // always coarse
  // Alternate states, each lasting an exponential time of its mean, until true_ns.
  while (tick_state_end_true_ns_ <= true_ns) {
    coarse_ = !coarse_;
    const double mean_s = coarse_ ? coarse_mean_s_ : fine_mean_s_;
    tick_state_end_true_ns_ += std::max<core::TimeNs>(
        1, std::llround(-std::log(1.0 - tick_rng_.Uniform01()) * mean_s * 1e9));
  }
  return coarse_;
}

void HostEventLoop::OnClockChanged(core::TimeNs step_ns) {
  // A uniform shift keeps the heap's order.
  for (Entry& entry : heap_) {
    const core::TimeNs deadline_ns =
        std::clamp(entry.deadline_ns, -HostClock::kTimeLimitNs, HostClock::kTimeLimitNs);
    entry.deadline_ns =
        std::clamp(deadline_ns + step_ns, -HostClock::kTimeLimitNs, HostClock::kTimeLimitNs);
  }
  // The armed wake-up was computed on the old model: arm again.
  armed_ = false;
  ++wake_generation_;
  if (!running_timers_) Arm();
}

void HostEventLoop::BusyFor(core::TimeNs duration_ns) {
  busy_until_true_ns_ =
      std::max(busy_until_true_ns_,
               SaturatingAdd(simulator_.now_ns(), std::max<core::TimeNs>(0, duration_ns)));
  // Timers due meanwhile wait for it: re-arm no earlier than its end.
  if (armed_ && armed_true_ns_ < busy_until_true_ns_) {
    armed_ = false;
    ++wake_generation_;
  }
  if (!running_timers_) Arm();
}

core::TimerId HostEventLoop::CallAt(core::TimeNs deadline_ns, std::function<void()> callback) {
  if (!callback) throw std::invalid_argument("netsim::HostEventLoop::CallAt: empty callback");
  if (pending_count_ >= kMaxPendingTimers) {
    throw std::runtime_error("netsim::HostEventLoop: more than " +
                             std::to_string(kMaxPendingTimers) + " timers pending");
  }
  // Take a slot and give it a fresh id.
  std::uint32_t slot_index = 0;
  if (free_slots_.empty()) {
    slot_index = static_cast<std::uint32_t>(slots_.size());
    slots_.emplace_back();
  } else {
    slot_index = free_slots_.back();
    free_slots_.pop_back();
  }
  Slot& slot = slots_[slot_index];
  ++slot.generation;
  slot.id = (static_cast<core::TimerId>(slot.generation) << 32) | slot_index;
  slot.callback = std::move(callback);
  const core::TimerId id = slot.id;
  // Queue it on its (tick-rounded) deadline: the tick in force now.
  const core::TimeNs tick_ns = CoarseTickAt(simulator_.now_ns()) ? coarse_tick_ns_ : tick_ns_;
  const core::TimeNs effective_deadline_ns =
      tick_ns > 0
          ? CeilToStep(std::clamp(deadline_ns, -HostClock::kTimeLimitNs, HostClock::kTimeLimitNs),
                       tick_ns)
          : deadline_ns;
  heap_.push_back(Entry{effective_deadline_ns, next_sequence_++, id});
  std::push_heap(heap_.begin(), heap_.end(), FiresAfter{});
  ++pending_count_;
  // While timers run, the loop re-arms itself when they are done.
  if (!running_timers_) Arm();
  return id;
}

bool HostEventLoop::Cancel(core::TimerId timer_id) {
  // Free the slot; its heap entry turns stale and is skipped when it reaches the top.
  const std::uint64_t slot_index = timer_id & 0xffffffffULL;
  if (timer_id == 0 || slot_index >= slots_.size()) return false;
  Slot& slot = slots_[slot_index];
  if (slot.id != timer_id) return false;
  slot.id = 0;
  slot.callback = nullptr;
  free_slots_.push_back(static_cast<std::uint32_t>(slot_index));
  --pending_count_;
  CompactIfMostlyStale();
  return true;
}

void HostEventLoop::DropStaleTop() {
  while (!heap_.empty() && slots_[heap_.front().id & 0xffffffffULL].id != heap_.front().id) {
    std::pop_heap(heap_.begin(), heap_.end(), FiresAfter{});
    heap_.pop_back();
  }
}

core::TimeNs HostEventLoop::SampleLatencyNs() {
  double latency_ns = latency_us_.Sample(wakeup_rng_) * 1e3;
  if (stall_probability_ > 0.0 && wakeup_rng_.Bernoulli(stall_probability_)) {
    latency_ns += stall_ms_.Sample(wakeup_rng_) * 1e6;
  }
  return std::llround(latency_ns);
}

void HostEventLoop::CompactIfMostlyStale() {
  // Cancelled timers leave stale heap entries behind; rebuild the heap once they are the
  // large majority, so cancel-and-re-arm patterns (watchdogs) keep the heap bounded.
  if (heap_.size() < 1024 || heap_.size() < 4 * pending_count_) return;
  std::erase_if(heap_, [this](const Entry& entry) {
    return slots_[entry.id & 0xffffffffULL].id != entry.id;
  });
  std::make_heap(heap_.begin(), heap_.end(), FiresAfter{});
}

void HostEventLoop::Arm() {
  DropStaleTop();
  if (heap_.empty()) return;  // an armed wake-up, if any, finds nothing due and does nothing
  // When the earliest timer may fire: at once if already due, else after sleeping + latency.
  const core::TimeNs now_ns = simulator_.now_ns();
  const core::TimeNs due_true_ns = clock_.FirstTrueTimeReading(heap_.front().deadline_ns);
  core::TimeNs wake_true_ns =
      due_true_ns <= now_ns ? now_ns : SaturatingAdd(due_true_ns, SampleLatencyNs());
  wake_true_ns = std::max(wake_true_ns, busy_until_true_ns_);  // not while busy
  // Keep an earlier wake-up already scheduled (it re-arms after running what is due).
  if (armed_ && armed_true_ns_ <= wake_true_ns) return;
  armed_ = true;
  armed_true_ns_ = wake_true_ns;
  const std::uint64_t generation = ++wake_generation_;
  simulator_.ScheduleAt(wake_true_ns, [this, generation] { OnWakeup(generation); });
}

void HostEventLoop::OnWakeup(std::uint64_t wake_generation) {
  if (wake_generation != wake_generation_) return;  // superseded by an earlier wake-up
  armed_ = false;
  // Run every due timer in (deadline, insertion) order, including ones the callbacks add.
  running_timers_ = true;
  struct ResetFlag {
    bool& flag;
    ~ResetFlag() { flag = false; }
  } reset{running_timers_};
  const core::TimeNs host_now_ns = clock_.NowNs();
  for (int run = 0; run < kMaxTimersPerWakeup; ++run) {
    if (busy_until_true_ns_ > simulator_.now_ns()) break;  // a callback made the loop busy
    DropStaleTop();
    if (heap_.empty() || heap_.front().deadline_ns > host_now_ns) break;
    std::pop_heap(heap_.begin(), heap_.end(), FiresAfter{});
    const Entry entry = heap_.back();
    heap_.pop_back();
    const std::uint32_t slot_index = static_cast<std::uint32_t>(entry.id & 0xffffffffULL);
    std::function<void()> callback = std::move(slots_[slot_index].callback);
    slots_[slot_index].callback = nullptr;
    slots_[slot_index].id = 0;
    free_slots_.push_back(slot_index);
    --pending_count_;
    ++timers_fired_;
    callback();
  }
  running_timers_ = false;
  // Sleep until the next timer (or run on at once if the per-wake-up cap was hit).
  Arm();
}

}  // namespace trigait::netsim
