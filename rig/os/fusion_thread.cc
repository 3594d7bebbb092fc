#include "rig/os/fusion_thread.h"

#include <algorithm>

namespace trigait::rig::os {

FusionThread::FusionThread(std::unique_ptr<CycleFusion> fusion, std::size_t max_queued_cycles,
                           std::size_t wake_after_cycles)
    : fusion_(std::move(fusion)),
      max_queued_cycles_(std::max<std::size_t>(1, max_queued_cycles)),
      wake_after_cycles_(std::clamp<std::size_t>(wake_after_cycles, 1, max_queued_cycles_)) {
  counts_ = fusion_->counts();
  thread_ = std::thread([this] { Run(); });
}

FusionThread::~FusionThread() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_one();
  thread_.join();
}

void FusionThread::Submit(std::int64_t cycle, std::map<int, MeasurementMessage> inputs) {
  std::unique_lock lock(mutex_);
  // Full: wait until the thread has taken the queue.
  if (queue_.size() >= max_queued_cycles_) {
    submit_waiting_ = true;
    room_.wait(lock, [this] { return queue_.size() < max_queued_cycles_; });
    submit_waiting_ = false;
  }
  queue_.emplace_back(cycle, std::move(inputs));
  const bool wake = idle_ && queue_.size() >= wake_after_cycles_;
  lock.unlock();
  if (wake) work_ready_.notify_one();
}

void FusionThread::TakeEstimates(std::vector<FusedEstimate>& estimates) {
  // Nothing new (the common case between two batches): no lock.
  if (!has_done_.load(std::memory_order_acquire)) return;
  std::lock_guard lock(mutex_);
  MoveEstimates(done_, estimates);
  has_done_.store(false, std::memory_order_release);
}

void FusionThread::Wait() {
  std::unique_lock lock(mutex_);
  // The thread may sleep on fewer cycles than wake it: wake it for them.
  if (!queue_.empty()) work_ready_.notify_one();
  idle_done_.wait(lock, [this] { return queue_.empty() && !busy_; });
}

FusionCounts FusionThread::counts() const {
  std::lock_guard lock(mutex_);
  return counts_;
}

void FusionThread::Run() {
  // The thread takes every queued cycle at once and fuses them outside the lock, into a vector
  // of its own, then publishes their estimates and the counts under it: one lock per batch,
  // so that the loop seldom finds it taken.
  std::deque<std::pair<std::int64_t, std::map<int, MeasurementMessage>>> batch;
  std::vector<FusedEstimate> estimates;
  std::unique_lock lock(mutex_);
  while (true) {
    // Sleep while there is nothing to fuse (Submit wakes the thread when enough is queued;
    // Wait and the destructor whatever is).
    if (queue_.empty() && !stopping_) {
      idle_ = true;
      work_ready_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      idle_ = false;
    }
    if (queue_.empty()) return;  // stopping, nothing left
    batch.swap(queue_);
    busy_ = true;
    const bool wake_submit = submit_waiting_;
    lock.unlock();
    if (wake_submit) room_.notify_one();
    estimates.clear();
    for (const auto& [cycle, inputs] : batch) fusion_->Fuse(cycle, inputs, estimates);
    batch.clear();
    lock.lock();
    // Handed over by swapping (no copy under the lock) unless the loop left some untaken.
    MoveEstimates(estimates, done_);
    has_done_.store(!done_.empty(), std::memory_order_release);
    counts_ = fusion_->counts();
    busy_ = false;
    if (queue_.empty()) idle_done_.notify_all();  // Wait() may be waiting for this
  }
}

}  // namespace trigait::rig::os
