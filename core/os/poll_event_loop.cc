#include "core/os/poll_event_loop.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace trigait::core::os {
namespace {

// Process-wide state of EnableSignalStop: signal dispositions are per process, so one loop owns
// them. The handler touches only lock-free atomics and write(2) (async-signal-safe).
std::atomic<int> g_signal_wake_fd{-1};
std::atomic<int> g_pending_signal{0};
PollEventLoop* g_signal_loop = nullptr;
struct sigaction g_old_sigint;
struct sigaction g_old_sigterm;

extern "C" void StopSignalHandler(int signal_number) {
  const int saved_errno = errno;
  g_pending_signal.store(signal_number);
  const int fd = g_signal_wake_fd.load();
  if (fd >= 0) {
    const char byte = 1;
    [[maybe_unused]] const ssize_t written = write(fd, &byte, 1);
  }
  errno = saved_errno;
}

std::string ErrnoText(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

PollEventLoop::PollEventLoop(SteadyClock clock) : clock_(clock) {
  // The wake-up self-pipe, non-blocking at both ends.
  int fds[2];
  if (pipe2(fds, O_NONBLOCK | O_CLOEXEC) != 0) {
    throw std::runtime_error(ErrnoText("PollEventLoop: pipe2 failed"));
  }
  wake_read_fd_ = fds[0];
  wake_write_fd_ = fds[1];
}

PollEventLoop::~PollEventLoop() {
  // Give the signals back before the pipe disappears.
  if (signal_stop_enabled_) {
    sigaction(SIGINT, &g_old_sigint, nullptr);
    sigaction(SIGTERM, &g_old_sigterm, nullptr);
    g_signal_wake_fd.store(-1);
    g_signal_loop = nullptr;
  }
  close(wake_read_fd_);
  close(wake_write_fd_);
}

TimerId PollEventLoop::CallAt(TimeNs deadline_ns, std::function<void()> callback) {
  // Store the callback by id, push (deadline, id) onto the min-heap.
  const TimerId id = next_timer_id_++;
  callbacks_.emplace(id, std::move(callback));
  heap_.push_back(HeapEntry{deadline_ns, id});
  std::push_heap(heap_.begin(), heap_.end(), HeapEntry::Later);
  return id;
}

bool PollEventLoop::Cancel(TimerId timer_id) {
  // The heap entry stays until it reaches the top or the heap is compacted.
  const bool erased = callbacks_.erase(timer_id) > 0;
  if (erased) MaybeCompact();
  return erased;
}

void PollEventLoop::MaybeCompact() {
  const std::size_t cancelled = heap_.size() - callbacks_.size();
  if (heap_.size() < 64 || cancelled * 2 <= heap_.size()) return;
  std::erase_if(heap_, [this](const HeapEntry& e) { return !callbacks_.contains(e.id); });
  std::make_heap(heap_.begin(), heap_.end(), HeapEntry::Later);
}

void PollEventLoop::PopTop() {
  std::pop_heap(heap_.begin(), heap_.end(), HeapEntry::Later);
  heap_.pop_back();
}

bool PollEventLoop::NextDeadline(TimeNs* deadline_ns) {
  // Drop cancelled entries off the top.
  while (!heap_.empty() && !callbacks_.contains(heap_.front().id)) PopTop();
  if (heap_.empty()) return false;
  *deadline_ns = heap_.front().deadline_ns;
  return true;
}

void PollEventLoop::FireDueTimers(TimeNs now_ns, TimerId id_limit) {
  TimeNs deadline_ns = 0;
  while (!stop_requested_.load() && NextDeadline(&deadline_ns) && deadline_ns <= now_ns) {
    const TimerId id = heap_.front().id;
    // Timers added during this round wait for the next one (I/O is polled in between).
    if (id >= id_limit) break;
    PopTop();
    // Take the callback out first: it may add or cancel timers, including itself.
    const auto it = callbacks_.find(id);
    std::function<void()> callback = std::move(it->second);
    callbacks_.erase(it);
    if (callback) callback();
  }
}

void PollEventLoop::WatchReadable(int fd, std::function<void()> callback) {
  if (fd < 0) throw std::invalid_argument("PollEventLoop::WatchReadable: negative fd");
  if (!callback) throw std::invalid_argument("PollEventLoop::WatchReadable: empty callback");
  watches_[fd] = Watch{next_registration_++,
                       std::make_shared<const std::function<void()>>(std::move(callback))};
}

bool PollEventLoop::Unwatch(int fd) { return watches_.erase(fd) > 0; }

void PollEventLoop::Stop() {
  stop_requested_.store(true);
  const char byte = 1;
  [[maybe_unused]] const ssize_t written = write(wake_write_fd_, &byte, 1);
}

void PollEventLoop::EnableSignalStop() {
  if (signal_stop_enabled_) return;
  if (g_signal_loop != nullptr) {
    throw std::runtime_error(
        "PollEventLoop::EnableSignalStop: another loop already owns SIGINT/SIGTERM");
  }
  // Install the handler for both signals, keeping the old dispositions to restore.
  struct sigaction action;
  std::memset(&action, 0, sizeof(action));
  action.sa_handler = StopSignalHandler;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  g_signal_wake_fd.store(wake_write_fd_);
  g_pending_signal.store(0);
  if (sigaction(SIGINT, &action, &g_old_sigint) != 0) {
    g_signal_wake_fd.store(-1);
    throw std::runtime_error(ErrnoText("PollEventLoop::EnableSignalStop: sigaction(SIGINT)"));
  }
  if (sigaction(SIGTERM, &action, &g_old_sigterm) != 0) {
    sigaction(SIGINT, &g_old_sigint, nullptr);
    g_signal_wake_fd.store(-1);
    throw std::runtime_error(ErrnoText("PollEventLoop::EnableSignalStop: sigaction(SIGTERM)"));
  }
  g_signal_loop = this;
  signal_stop_enabled_ = true;
}

void PollEventLoop::HandleWakeUp() {
  // Empty the pipe (bounded: it holds at most a pipe buffer of bytes).
  char buffer[256];
  while (read(wake_read_fd_, buffer, sizeof(buffer)) > 0) {
  }
  if (signal_stop_enabled_) {
    const int signal_number = g_pending_signal.exchange(0);
    if (signal_number != 0) {
      stopped_by_signal_ = signal_number;
      stop_requested_.store(true);
    }
  }
}

int PollEventLoop::PollOnce(const TimeNs* wait_until_ns) {
  // The fds to wait on: the wake-up pipe first, then every watch.
  std::vector<pollfd> fds;
  std::vector<std::uint64_t> registrations;
  fds.reserve(watches_.size() + 1);
  registrations.reserve(watches_.size());
  fds.push_back(pollfd{wake_read_fd_, POLLIN, 0});
  for (const auto& [fd, watch] : watches_) {
    fds.push_back(pollfd{fd, POLLIN, 0});
    registrations.push_back(watch.registration);
  }

  // The timeout, never negative; null waits forever.
  timespec timeout{};
  const timespec* timeout_ptr = nullptr;
  if (wait_until_ns != nullptr) {
    const TimeNs wait_ns = std::max<TimeNs>(0, *wait_until_ns - clock_.NowNs());
    timeout.tv_sec = static_cast<time_t>(wait_ns / kNsPerS);
    timeout.tv_nsec = static_cast<long>(wait_ns % kNsPerS);
    timeout_ptr = &timeout;
  }
  const int ready = ppoll(fds.data(), static_cast<nfds_t>(fds.size()), timeout_ptr, nullptr);
  if (ready < 0) {
    if (errno != EINTR) ++poll_error_count_;
    return 0;
  }
  if (ready == 0) return 0;

  if (fds[0].revents != 0) HandleWakeUp();
  // Dispatch in fd order; skip fds unwatched or re-watched by an earlier callback.
  for (std::size_t i = 1; i < fds.size() && !stop_requested_.load(); ++i) {
    if (fds[i].revents == 0) continue;
    const auto it = watches_.find(fds[i].fd);
    if (it == watches_.end() || it->second.registration != registrations[i - 1]) continue;
    if ((fds[i].revents & POLLNVAL) != 0) {
      // Closed without Unwatch: drop it instead of spinning on it.
      watches_.erase(it);
      ++invalid_fd_count_;
      continue;
    }
    const auto callback = it->second.callback;
    (*callback)();
  }
  return ready;
}

void PollEventLoop::RunLoop(const TimeNs* host_deadline_ns) {
  while (!stop_requested_.load()) {
    // Input already waiting goes before the timers now due: when the process was not running
    // (preempted, a slow callback), a datagram that arrived before a timer's deadline must not
    // be handled after it (the server would call a measurement sent in time stale).
    TimeNs now_ns = clock_.NowNs();
    TimeNs first_deadline_ns = 0;
    // All of it: a flood must not make a genuine datagram that came before the deadline wait
    // behind the timer (each round takes a socket's kMaxDatagramsPerWakeUp; the rounds are
    // bounded, so a flood faster than the loop cannot starve the timers either).
    if (!watches_.empty() && NextDeadline(&first_deadline_ns) && first_deadline_ns <= now_ns) {
      const TimeNs no_wait_ns = now_ns;
      for (int round = 0; round < kMaxInputRoundsBeforeTimers; ++round) {
        if (PollOnce(&no_wait_ns) == 0 || stop_requested_.load()) break;  // zero timeout
      }
      if (stop_requested_.load()) break;
      now_ns = clock_.NowNs();
    }
    // Timers due now (added before this round).
    FireDueTimers(now_ns, next_timer_id_);
    if (stop_requested_.load()) break;

    // What to wait for: the next timer, the deadline, or (Run only) fds forever.
    TimeNs next_timer_ns = 0;
    const bool has_timer = NextDeadline(&next_timer_ns);
    if (host_deadline_ns != nullptr && now_ns >= *host_deadline_ns &&
        (!has_timer || next_timer_ns > *host_deadline_ns)) {
      break;
    }
    TimeNs wait_until_ns = std::numeric_limits<TimeNs>::max();
    if (has_timer) wait_until_ns = next_timer_ns;
    if (host_deadline_ns != nullptr) wait_until_ns = std::min(wait_until_ns, *host_deadline_ns);
    const bool wait_forever = wait_until_ns == std::numeric_limits<TimeNs>::max();
    if (wait_forever && watches_.empty()) {
      // Nothing can ever happen; still note a signal that arrived during the last callbacks.
      HandleWakeUp();
      break;
    }
    PollOnce(wait_forever ? nullptr : &wait_until_ns);
  }
  stop_requested_.store(false);
}

void PollEventLoop::Run() { RunLoop(nullptr); }

void PollEventLoop::RunUntil(TimeNs host_deadline_ns) { RunLoop(&host_deadline_ns); }

}  // namespace trigait::core::os
