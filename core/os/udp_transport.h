#pragma once
// The real Transport: one IPv4 UDP socket on a PollEventLoop.
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "core/os/poll_event_loop.h"
#include "core/transport.h"

namespace trigait::core::os {

/// A non-blocking IPv4 UDP socket bound to an Endpoint and registered on a PollEventLoop.
///
/// Hosts are dotted IPv4 addresses ("127.0.0.1"); "localhost" means 127.0.0.1 and "" or
/// "0.0.0.0" all interfaces (no DNS: a lookup could block the loop). Port 0 binds an ephemeral
/// port; local_endpoint() reports the real one.
///
/// Receive times come from the kernel (SO_TIMESTAMPNS, a CLOCK_REALTIME stamp taken when the
/// packet arrived): the datagram's age, realtime-now minus the stamp, is measured right after
/// recvmsg and subtracted from the loop's SteadyClock reading, which puts the stamp on the
/// loop's time base without assuming the two clocks agree. A missing or implausible stamp
/// (negative age, or older than 10 s: the realtime clock stepped) falls back to the clock read at
/// receive. Every wake-up drains the socket (at most kMaxDatagramsPerWakeUp, the rest on the
/// next one). Datagrams longer than kMaxPayloadBytes arrive truncated (MSG_TRUNC): they are
/// dropped and counted. Run-time errors are counted, never thrown.
///
/// Thread: the loop's thread only. The loop must outlive this object.
class UdpTransport : public Transport {
 public:
  /// Counters of what happened on the socket since construction.
  struct Counters {
    std::uint64_t datagrams_sent = 0;
    std::uint64_t bytes_sent = 0;
    std::uint64_t sends_rejected_too_large = 0;        ///< Payload over kMaxPayloadBytes.
    std::uint64_t sends_rejected_bad_destination = 0;  ///< Host not an IPv4 address, port 0.
    std::uint64_t send_errors = 0;         ///< sendto failed (full buffer, unreachable, ...).
    std::uint64_t datagrams_received = 0;  ///< Delivered to the handler (or dropped if none).
    std::uint64_t bytes_received = 0;
    std::uint64_t truncated_dropped = 0;         ///< Longer than kMaxPayloadBytes: dropped.
    std::uint64_t receive_errors = 0;            ///< recvmsg failed with anything but EAGAIN/EINTR.
    std::uint64_t kernel_timestamps = 0;         ///< Receive time from SO_TIMESTAMPNS.
    std::uint64_t fallback_timestamps = 0;       ///< Receive time from the clock at recvmsg.
    std::uint64_t received_without_handler = 0;  ///< Arrived before SetReceiveHandler.
    /// Datagrams the kernel dropped because the receive buffer was full (SO_RXQ_OVFL; as of the
    /// last datagram read).
    std::uint64_t kernel_overflow_drops = 0;
  };

  /// The most datagrams handled per wake-up of the loop (a bound, so other work still runs).
  static constexpr int kMaxDatagramsPerWakeUp = 256;

  /// Opens, binds and registers the socket. `receive_buffer_bytes` > 0 asks for that socket
  /// receive buffer (SO_RCVBUF; the kernel caps it at net.core.rmem_max), 0 keeps the OS default
  /// (about 200 KB on Linux: a few hundred small datagrams; more arriving before the loop reads
  /// are dropped by the kernel and counted in kernel_overflow_drops). Throws
  /// std::runtime_error naming the address (and the OS reason) if the host is not an IPv4
  /// address or the socket cannot be made or bound; std::invalid_argument for a negative size.
  UdpTransport(PollEventLoop& loop, const Endpoint& bind_endpoint, int receive_buffer_bytes = 0);
  /// Unregisters from the loop and closes the socket.
  ~UdpTransport() override;
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;

  /// The same as the constructor, for callers that hold transports by pointer.
  static std::unique_ptr<UdpTransport> Open(PollEventLoop& loop, const Endpoint& bind_endpoint,
                                            int receive_buffer_bytes = 0);

  /// Sends at once (never blocks). False if the payload is too large, the destination is not an
  /// IPv4 address with a port, or the kernel refused it (counted in counters()).
  bool SendTo(const Endpoint& destination, std::span<const std::uint8_t> payload) override;
  void SetReceiveHandler(std::function<void(const Datagram&)> handler) override;
  Endpoint local_endpoint() const override { return local_endpoint_; }
  /// The socket's receive buffer as the kernel reports it (SO_RCVBUF, bookkeeping included).
  int receive_buffer_bytes() const;

  const Counters& counters() const { return counters_; }

 private:
  // Called by the loop when the socket is readable: drains it.
  void OnReadable();

  PollEventLoop& loop_;
  int fd_ = -1;
  Endpoint local_endpoint_;
  std::shared_ptr<const std::function<void(const Datagram&)>> handler_;
  std::vector<std::uint8_t> receive_buffer_;
  Counters counters_;
};

}  // namespace trigait::core::os
