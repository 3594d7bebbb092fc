#pragma once
// The real event loop: one thread, poll(2) for readable file descriptors, timers on a
// SteadyClock.
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <unordered_map>
#include <vector>

#include "core/event_loop.h"
#include "core/os/steady_clock.h"

namespace trigait::core::os {

/// A single-threaded event loop over ppoll(2) (nanosecond timeouts). Timers are kept in a
/// min-heap keyed by
/// (deadline, insertion order), so equal deadlines fire in the order they were added; a
/// cancelled timer is dropped lazily when it reaches the top (the heap is compacted when more
/// than half of it is cancelled). Timers never fire early: the loop re-reads the clock before
/// firing. Timers that become due in one round fire before file-descriptor callbacks of the
/// next poll, and timers added by a callback wait for the next round (so I/O is not starved).
///
/// Thread: every method except Stop() must be called on the thread that runs the loop. Stop()
/// may be called from a callback, another thread, or (through EnableSignalStop) a signal.
class PollEventLoop : public EventLoop {
 public:
  /// A loop whose timers run on `clock` (copied; the default is the plain steady clock).
  /// Throws std::runtime_error if its wake-up pipe cannot be created.
  explicit PollEventLoop(SteadyClock clock = SteadyClock());
  ~PollEventLoop() override;
  PollEventLoop(const PollEventLoop&) = delete;
  PollEventLoop& operator=(const PollEventLoop&) = delete;

  const Clock& clock() const override { return clock_; }
  /// The same clock with its concrete type (UdpTransport converts kernel stamps with it).
  const SteadyClock& steady_clock() const { return clock_; }

  TimerId CallAt(TimeNs deadline_ns, std::function<void()> callback) override;
  bool Cancel(TimerId timer_id) override;

  /// Calls `callback` on the loop thread whenever `fd` is readable (or has an error or hang-up:
  /// the callback's read then reports it). Replaces an earlier watch of the same fd. The loop
  /// does not own `fd`; close it only after Unwatch. A watched fd that turns out closed
  /// (POLLNVAL) is unwatched automatically and counted in invalid_fd_count().
  /// Throws std::invalid_argument for fd < 0 or an empty callback.
  void WatchReadable(int fd, std::function<void()> callback);
  /// Stops watching `fd`. Returns false if it was not watched. Safe from inside callbacks.
  bool Unwatch(int fd);

  /// Runs timers and fd callbacks until Stop() is called, or until there is nothing left to
  /// wait for (no pending timer and no watched fd), then returns. Run() again to continue.
  void Run();
  /// Like Run(), but returns at the latest once clock().NowNs() >= host_deadline_ns and every
  /// timer due at or before the deadline has fired. If the deadline has passed it only runs the
  /// due timers. Unlike Run() it waits for the deadline even with nothing to do.
  void RunUntil(TimeNs host_deadline_ns);
  /// Makes the running Run()/RunUntil() return after the current callback. A Stop() while the
  /// loop is not running makes the next Run()/RunUntil() return at once. Thread-safe and
  /// async-signal-safe (an atomic flag and a write(2) to the wake-up pipe).
  void Stop();

  /// Makes SIGINT and SIGTERM stop this loop (a self-pipe written by the signal handler).
  /// The previous handlers are restored by the destructor. At most one loop in the process can
  /// have this at a time: throws std::runtime_error otherwise, or if the pipe cannot be made.
  void EnableSignalStop();
  /// The last signal that stopped the loop (SIGINT or SIGTERM), or 0.
  int stopped_by_signal() const { return stopped_by_signal_; }

  /// Number of pending (not fired, not cancelled) timers.
  std::size_t pending_timer_count() const { return callbacks_.size(); }
  /// Number of watched fds.
  std::size_t watched_fd_count() const { return watches_.size(); }
  /// Number of watched fds that were found closed (POLLNVAL) and unwatched.
  std::uint64_t invalid_fd_count() const { return invalid_fd_count_; }
  /// Number of ppoll calls that failed with anything other than EINTR.
  std::uint64_t poll_error_count() const { return poll_error_count_; }

 private:
  struct HeapEntry {
    TimeNs deadline_ns;
    TimerId id;  // Also the insertion order.
    // Ordering for a min-heap with std::push_heap (which builds a max-heap of `Later`).
    static bool Later(const HeapEntry& a, const HeapEntry& b) {
      return a.deadline_ns != b.deadline_ns ? a.deadline_ns > b.deadline_ns : a.id > b.id;
    }
  };
  struct Watch {
    std::uint64_t registration;  // Distinguishes a re-watch of the same fd during dispatch.
    std::shared_ptr<const std::function<void()>> callback;  // Shared: survives self-Unwatch.
  };

  // Runs the loop; a null deadline means none.
  void RunLoop(const TimeNs* host_deadline_ns);
  // Fires every due timer (deadline <= now_ns) whose id is below `id_limit`.
  void FireDueTimers(TimeNs now_ns, TimerId id_limit);
  // The deadline of the earliest live timer (dropping cancelled ones off the top); false if none.
  bool NextDeadline(TimeNs* deadline_ns);
  void PopTop();
  // Rebuilds the heap without cancelled entries once they outnumber the live ones.
  void MaybeCompact();
  // Waits in ppoll until `wait_until_ns` (forever if null) and dispatches readable fds.
  // Input rounds before due timers (each up to a socket's kMaxDatagramsPerWakeUp).
  static constexpr int kMaxInputRoundsBeforeTimers = 64;
  // Returns how many fds were ready (0 on a timeout or an error).
  int PollOnce(const TimeNs* wait_until_ns);
  // Empties the wake-up pipe and turns a pending signal into a stop.
  void HandleWakeUp();

  SteadyClock clock_;
  std::vector<HeapEntry> heap_;
  std::unordered_map<TimerId, std::function<void()>> callbacks_;
  TimerId next_timer_id_ = 1;
  std::map<int, Watch> watches_;
  std::uint64_t next_registration_ = 1;
  std::atomic<bool> stop_requested_{false};
  // Self-pipe: Stop() and the signal handler write a byte, the loop polls the read end.
  int wake_read_fd_ = -1;
  int wake_write_fd_ = -1;
  bool signal_stop_enabled_ = false;
  int stopped_by_signal_ = 0;
  std::uint64_t invalid_fd_count_ = 0;
  std::uint64_t poll_error_count_ = 0;
};

}  // namespace trigait::core::os
