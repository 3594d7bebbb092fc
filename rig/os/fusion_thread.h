#pragma once
// A FusionRunner (rig/fusion_runner.h) with a thread of its own: the server's loop hands it
// each cycle's measurements as the cycle's fusion time comes and takes the estimates back
// later, in the same order, to pass them on from its own thread. The estimates are those of
// InlineFusion to the bit: one thread fuses the cycles one after the other, in the order they
// were handed over; only when they reach the loop changes. It spares the loop the fusion's
// work (the loop answers clock-sync requests and takes datagrams meanwhile) and, in the
// simulation, lets the fusion run on a second core. (In rig/os/: production code starts no
// threads of its own; this is one the application chooses to hand the server.)
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "rig/fusion_runner.h"

namespace trigait::rig::os {

class FusionThread final : public FusionRunner {
 public:
  /// Starts the thread, which alone touches `fusion` (but after Wait()). At most
  /// `max_queued_cycles` (>= 1) cycles wait for the thread, and as many in the batch it fuses:
  /// Submit blocks beyond (a bounded memory, whatever the speeds). An idle thread is woken once
  /// `wake_after_cycles` (1 to max_queued_cycles) are queued, not for each cycle: a wake-up
  /// costs the loop more than a cycle's fusion (measured on ideal.yaml: waking it for each ran
  /// the simulation 30 % slower than fusing on the loop), at the price of estimates up to that
  /// many cycles late (a simulation's choice more than a live display's).
  explicit FusionThread(std::unique_ptr<CycleFusion> fusion, std::size_t max_queued_cycles = 256,
                        std::size_t wake_after_cycles = 64);
  /// Fuses what was submitted, then stops the thread (the estimates not taken are dropped).
  ~FusionThread() override;
  FusionThread(const FusionThread&) = delete;
  FusionThread& operator=(const FusionThread&) = delete;

  /// Queues `cycle` (after every cycle submitted before) with its measurements.
  void Submit(std::int64_t cycle, std::map<int, MeasurementMessage> inputs) override;
  /// Appends to `estimates` those of the cycles fused since the last call, in order.
  void TakeEstimates(std::vector<FusedEstimate>& estimates) override;
  /// Waits until every submitted cycle is fused (then the fusion's counts may be read).
  void Wait() override;
  /// The fusion's counts as of the last cycle fused (safe at any time).
  FusionCounts counts() const override;
  const CycleFusion& fusion() const override { return *fusion_; }

 private:
  void Run();

  std::unique_ptr<CycleFusion> fusion_;
  const std::size_t max_queued_cycles_;
  const std::size_t wake_after_cycles_;
  mutable std::mutex mutex_;
  std::condition_variable work_ready_;  // cycles queued, or stopping
  std::condition_variable room_;        // the queue was taken (Submit waits when it is full)
  std::condition_variable idle_done_;   // the queue is empty and the thread idle (Wait)
  std::deque<std::pair<std::int64_t, std::map<int, MeasurementMessage>>> queue_;
  std::vector<FusedEstimate> done_;    // fused, not yet taken
  std::atomic<bool> has_done_{false};  // done_ is not empty (read without the lock)
  FusionCounts counts_;                // a copy of the fusion's, as of the last cycle fused
  bool busy_ = false;                  // the thread is fusing a batch
  bool idle_ = false;                  // the thread waits for work
  bool submit_waiting_ = false;        // Submit waits for room
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace trigait::rig::os
