#include "netsim/simulator.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace trigait::netsim {
namespace {

constexpr std::uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ULL;
constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;

// Heap order: "a runs after b", which makes std::push_heap/pop_heap a min-heap on
// (time, sequence).
struct RunsAfter {
  template <typename Entry>
  bool operator()(const Entry& a, const Entry& b) const {
    if (a.time_ns != b.time_ns) return a.time_ns > b.time_ns;
    return a.sequence > b.sequence;
  }
};

// FNV-1a over the 8 bytes of `word`, least significant first.
std::uint64_t HashWord(std::uint64_t hash, std::uint64_t word) {
  for (int byte = 0; byte < 8; ++byte) {
    hash ^= (word >> (8 * byte)) & 0xffU;
    hash *= kFnvPrime;
  }
  return hash;
}

}  // namespace

Simulator::Simulator() : trace_hash_(kFnvOffsetBasis), true_clock_(*this) {}

void Simulator::ScheduleAt(core::TimeNs true_time_ns, std::function<void()> callback) {
  if (!callback) throw std::invalid_argument("netsim::Simulator::ScheduleAt: empty callback");
  if (heap_.size() >= kMaxPendingEvents) {
    throw std::runtime_error("netsim::Simulator: more than " + std::to_string(kMaxPendingEvents) +
                             " events pending");
  }
  // Store the callback in a free slot (or a new one).
  std::uint32_t slot = 0;
  if (free_slots_.empty()) {
    slot = static_cast<std::uint32_t>(callbacks_.size());
    callbacks_.push_back(std::move(callback));
  } else {
    slot = free_slots_.back();
    free_slots_.pop_back();
    callbacks_[slot] = std::move(callback);
  }
  // Queue it; the past is clamped to now so time never runs backward.
  heap_.push_back(Entry{std::max(true_time_ns, now_ns_), next_sequence_++, slot});
  std::push_heap(heap_.begin(), heap_.end(), RunsAfter{});
}

void Simulator::ScheduleAfter(core::TimeNs delay_ns, std::function<void()> callback) {
  ScheduleAt(delay_ns > 0 ? now_ns_ + delay_ns : now_ns_, std::move(callback));
}

bool Simulator::RunNext() {
  if (heap_.empty()) return false;
  // Take the earliest entry and its callback out before running it: the callback may
  // schedule more events, which can reallocate both vectors.
  std::pop_heap(heap_.begin(), heap_.end(), RunsAfter{});
  const Entry entry = heap_.back();
  heap_.pop_back();
  std::function<void()> callback = std::move(callbacks_[entry.slot]);
  callbacks_[entry.slot] = nullptr;
  free_slots_.push_back(entry.slot);
  // Advance time, fingerprint, run.
  now_ns_ = entry.time_ns;
  ++events_run_;
  trace_hash_ =
      HashWord(HashWord(trace_hash_, static_cast<std::uint64_t>(entry.time_ns)), entry.sequence);
  callback();
  return true;
}

void Simulator::RunUntil(core::TimeNs true_end_ns) {
  while (!heap_.empty() && heap_.front().time_ns <= true_end_ns) RunNext();
  now_ns_ = std::max(now_ns_, true_end_ns);
}

std::optional<core::TimeNs> Simulator::next_event_time_ns() const {
  if (heap_.empty()) return std::nullopt;
  return heap_.front().time_ns;
}

}  // namespace trigait::netsim
