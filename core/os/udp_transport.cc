#include "core/os/udp_transport.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>

namespace trigait::core::os {
namespace {

// A kernel stamp older than this is not believed (the realtime clock must have stepped).
constexpr TimeNs kMaxPlausibleAgeNs = 10 * kNsPerS;

// "127.0.0.1" -> sockaddr_in; "localhost" is loopback, "" and "0.0.0.0" any. No DNS.
std::optional<sockaddr_in> ToSockaddr(const Endpoint& endpoint) {
  sockaddr_in address;
  std::memset(&address, 0, sizeof(address));
  address.sin_family = AF_INET;
  address.sin_port = htons(endpoint.port);
  const std::string host = endpoint.host == "localhost" ? "127.0.0.1"
                           : endpoint.host.empty()      ? "0.0.0.0"
                                                        : endpoint.host;
  if (inet_pton(AF_INET, host.c_str(), &address.sin_addr) != 1) return std::nullopt;
  return address;
}

Endpoint FromSockaddr(const sockaddr_in& address) {
  char text[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &address.sin_addr, text, sizeof(text));
  return Endpoint{text, ntohs(address.sin_port)};
}

std::string Describe(const Endpoint& endpoint) {
  return "\"" + endpoint.host + ":" + std::to_string(endpoint.port) + "\"";
}

}  // namespace

UdpTransport::UdpTransport(PollEventLoop& loop, const Endpoint& bind_endpoint,
                           int receive_buffer_bytes)
    : loop_(loop), receive_buffer_(kMaxPayloadBytes) {
  if (receive_buffer_bytes < 0) {
    throw std::invalid_argument("UdpTransport: receive_buffer_bytes must be >= 0 for " +
                                Describe(bind_endpoint));
  }
  // Address, socket, options, bind; on any failure close and throw with the address.
  const std::optional<sockaddr_in> address = ToSockaddr(bind_endpoint);
  if (!address) {
    throw std::runtime_error("UdpTransport: cannot bind " + Describe(bind_endpoint) +
                             ": host is not an IPv4 address");
  }
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    throw std::runtime_error("UdpTransport: socket() failed for " + Describe(bind_endpoint) + ": " +
                             std::strerror(errno));
  }
  const int on = 1;
  // Kernel receive stamps and drop counts; without them (not fatal) receive times come from
  // the clock at recvmsg and drops go uncounted.
  [[maybe_unused]] const int stamps = setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));
  [[maybe_unused]] const int drops = setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on));
  if (receive_buffer_bytes > 0 && setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes,
                                             sizeof(receive_buffer_bytes)) != 0) {
    const std::string reason = std::strerror(errno);
    close(fd_);
    throw std::runtime_error("UdpTransport: cannot set the receive buffer of " +
                             Describe(bind_endpoint) + ": " + reason);
  }
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&*address), sizeof(*address)) != 0) {
    const std::string reason = std::strerror(errno);
    close(fd_);
    throw std::runtime_error("UdpTransport: cannot bind " + Describe(bind_endpoint) + ": " +
                             reason);
  }
  // The real endpoint (the ephemeral port if 0 was asked for).
  sockaddr_in bound;
  socklen_t bound_length = sizeof(bound);
  if (getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &bound_length) != 0) {
    const std::string reason = std::strerror(errno);
    close(fd_);
    throw std::runtime_error("UdpTransport: getsockname failed for " + Describe(bind_endpoint) +
                             ": " + reason);
  }
  local_endpoint_ = FromSockaddr(bound);
  loop_.WatchReadable(fd_, [this] { OnReadable(); });
}

UdpTransport::~UdpTransport() {
  loop_.Unwatch(fd_);
  close(fd_);
}

std::unique_ptr<UdpTransport> UdpTransport::Open(PollEventLoop& loop, const Endpoint& bind_endpoint,
                                                 int receive_buffer_bytes) {
  return std::make_unique<UdpTransport>(loop, bind_endpoint, receive_buffer_bytes);
}

int UdpTransport::receive_buffer_bytes() const {
  int size = 0;
  socklen_t length = sizeof(size);
  if (getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &size, &length) != 0) return 0;
  return size;
}

bool UdpTransport::SendTo(const Endpoint& destination, std::span<const std::uint8_t> payload) {
  if (payload.size() > kMaxPayloadBytes) {
    ++counters_.sends_rejected_too_large;
    return false;
  }
  const std::optional<sockaddr_in> address = ToSockaddr(destination);
  if (!address || destination.port == 0) {
    ++counters_.sends_rejected_bad_destination;
    return false;
  }
  // Non-blocking send; a full socket buffer is a loss, like the network dropping it.
  const ssize_t sent = sendto(fd_, payload.data(), payload.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                              reinterpret_cast<const sockaddr*>(&*address), sizeof(*address));
  if (sent < 0 || static_cast<std::size_t>(sent) != payload.size()) {
    ++counters_.send_errors;
    return false;
  }
  ++counters_.datagrams_sent;
  counters_.bytes_sent += payload.size();
  return true;
}

void UdpTransport::SetReceiveHandler(std::function<void(const Datagram&)> handler) {
  handler_ = handler
                 ? std::make_shared<const std::function<void(const Datagram&)>>(std::move(handler))
                 : nullptr;
}

void UdpTransport::OnReadable() {
  for (int i = 0; i < kMaxDatagramsPerWakeUp; ++i) {
    // One datagram with its control messages (the kernel timestamp).
    sockaddr_in source;
    std::memset(&source, 0, sizeof(source));
    iovec io{receive_buffer_.data(), receive_buffer_.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr message;
    std::memset(&message, 0, sizeof(message));
    message.msg_name = &source;
    message.msg_namelen = sizeof(source);
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof(control);
    const ssize_t received = recvmsg(fd_, &message, MSG_DONTWAIT);
    // Both clocks right after the datagram left the kernel, for the stamp's conversion.
    const TimeNs realtime_now_ns = SteadyClock::RawRealtimeNs();
    const TimeNs steady_now_ns = SteadyClock::RawSteadyNs();
    if (received < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) ++counters_.receive_errors;
      return;
    }
    if ((message.msg_flags & MSG_TRUNC) != 0) {
      ++counters_.truncated_dropped;
      continue;
    }

    // Receive time: the kernel stamp's age subtracted from the steady clock, or the clock now.
    TimeNs receive_steady_ns = steady_now_ns;
    bool kernel_stamp = false;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_RXQ_OVFL) {
        // The socket's cumulative count of datagrams dropped for a full buffer.
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof(dropped));
        counters_.kernel_overflow_drops = dropped;
        continue;
      }
      if (c->cmsg_type != SCM_TIMESTAMPNS) continue;
      timespec stamp;
      std::memcpy(&stamp, CMSG_DATA(c), sizeof(stamp));
      const TimeNs stamp_ns = static_cast<TimeNs>(stamp.tv_sec) * kNsPerS + stamp.tv_nsec;
      const TimeNs age_ns = realtime_now_ns - stamp_ns;
      if (age_ns >= 0 && age_ns <= kMaxPlausibleAgeNs) {
        receive_steady_ns = steady_now_ns - age_ns;
        kernel_stamp = true;
      }
    }
    ++(kernel_stamp ? counters_.kernel_timestamps : counters_.fallback_timestamps);

    Datagram datagram;
    datagram.source = FromSockaddr(source);
    const auto length = static_cast<std::size_t>(received);
    datagram.payload.assign(receive_buffer_.begin(),
                            receive_buffer_.begin() + static_cast<std::ptrdiff_t>(length));
    datagram.receive_time_ns = loop_.steady_clock().FromRawSteadyNs(receive_steady_ns);
    ++counters_.datagrams_received;
    counters_.bytes_received += length;

    // A copy of the handler pointer: the handler may replace itself.
    const auto handler = handler_;
    if (handler) {
      (*handler)(datagram);
    } else {
      ++counters_.received_without_handler;
    }
  }
}

}  // namespace trigait::core::os
