#pragma once
#include <compare>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/time.h"

namespace trigait::core {

/// Where a datagram goes or came from: a host (an IPv4 address for real sockets, a host name
/// for netsim) and a UDP port.
struct Endpoint {
  std::string host;
  std::uint16_t port = 0;

  auto operator<=>(const Endpoint&) const = default;
  /// "host:port".
  std::string ToString() const;
  /// Parses "host:port"; nullopt if there is no colon or the port is not 1..65535 (0..65535
  /// with `allow_any_port`, where 0 asks the OS for any free port when binding).
  static std::optional<Endpoint> Parse(std::string_view text, bool allow_any_port = false);
};

/// One received datagram.
struct Datagram {
  Endpoint source;
  std::vector<std::uint8_t> payload;
  /// When it arrived, on the receiving host's clock (kernel timestamp where the OS gives one).
  TimeNs receive_time_ns = 0;
};

/// Unreliable, unordered datagrams between hosts, like UDP: a send may be lost, duplicated,
/// delayed or reordered, and never blocks. Real: a UDP socket (core/os); simulated: a netsim
/// link. Handlers run on the owning event loop's thread.
class Transport {
 public:
  virtual ~Transport() = default;
  /// The largest payload a send accepts, in bytes.
  static constexpr std::size_t kMaxPayloadBytes = 65'000;

  /// Sends one datagram. Returns false only if it could not even be handed to the network
  /// (payload too large, unknown destination, socket error); true says nothing of delivery.
  virtual bool SendTo(const Endpoint& destination, std::span<const std::uint8_t> payload) = 0;

  /// Sets the function called for every datagram that arrives. Replaces any earlier handler.
  virtual void SetReceiveHandler(std::function<void(const Datagram&)> handler) = 0;

  /// The endpoint peers reach this transport at.
  virtual Endpoint local_endpoint() const = 0;
};

}  // namespace trigait::core
