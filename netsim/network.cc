#include "netsim/network.h"

#include <cmath>
#include <stdexcept>

namespace trigait::netsim {

core::ConfigProblems LinkConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("delay_ms_mean", delay_ms_mean, 0.0, 1e6)
      .Range("delay_ms_jitter", delay_ms_jitter, 0.0, 1e6)
      .Require(!(delay_ms_mean == 0.0 && delay_ms_jitter > 0.0), "delay_ms_jitter",
               "a jitter (> 0) needs delay_ms_mean > 0")
      .Range("loss_pct", loss_pct, 0.0, 100.0)
      .Require(queue_limit >= 1, "queue_limit", "must be at least 1");
  return check.problems();
}

void LinkConfig::Validate() const { core::ThrowIfInvalid("netsim::LinkConfig", Problems()); }

// ---- HostTransport ----

bool HostTransport::SendTo(const core::Endpoint& destination,
                           std::span<const std::uint8_t> payload) {
  return host_.network_.Send(host_, port_, destination, payload);
}

void HostTransport::SetReceiveHandler(std::function<void(const core::Datagram&)> handler) {
  handler_ = handler
                 ? std::make_shared<std::function<void(const core::Datagram&)>>(std::move(handler))
                 : nullptr;
}

core::Endpoint HostTransport::local_endpoint() const { return {host_.name_, port_}; }

void HostTransport::Deliver(const core::Datagram& datagram) {
  if (!handler_) return;
  // Keep the handler alive even if it replaces itself.
  const auto handler = handler_;
  (*handler)(datagram);
}

// ---- Host ----

Host::Host(Network& network, Simulator& simulator, std::string name, std::uint32_t index,
           const ClockConfig& clock_config, core::Rng wakeup_rng)
    : network_(network),
      name_(std::move(name)),
      index_(index),
      clock_(simulator, clock_config),
      loop_(simulator, clock_, wakeup_rng) {}

core::Transport& Host::OpenTransport(std::uint16_t port) {
  // Port 0: the first free ephemeral port.
  if (port == 0) {
    for (std::uint32_t candidate = kFirstEphemeralPort; candidate <= 65535; ++candidate) {
      if (!transports_.contains(static_cast<std::uint16_t>(candidate))) {
        port = static_cast<std::uint16_t>(candidate);
        break;
      }
    }
    if (port == 0) {
      throw std::invalid_argument("netsim::Host " + name_ + ": no free ephemeral port");
    }
  }
  if (transports_.contains(port)) {
    throw std::invalid_argument("netsim::Host " + name_ + ": port " + std::to_string(port) +
                                " is already in use");
  }
  auto transport = std::unique_ptr<HostTransport>(new HostTransport(*this, port));
  HostTransport& result = *transport;
  transports_.emplace(port, std::move(transport));
  return result;
}

HostTransport* Host::FindTransport(std::uint16_t port) {
  const auto found = transports_.find(port);
  return found == transports_.end() ? nullptr : found->second.get();
}

// ---- Network ----

Network::Network(Simulator& simulator, std::uint64_t seed)
    : simulator_(simulator),
      seed_(seed),
      default_delay_ms_(
          LogNormal::FromMeanStd(default_link_.delay_ms_mean, default_link_.delay_ms_jitter)) {}

Host& Network::AddHost(const std::string& name, const ClockConfig& clock) {
  if (name.empty()) throw std::invalid_argument("netsim::Network::AddHost: empty host name");
  if (hosts_by_name_.contains(name)) {
    throw std::invalid_argument("netsim::Network::AddHost: host " + name + " already exists");
  }
  const auto index = static_cast<std::uint32_t>(hosts_.size());
  auto host = std::unique_ptr<Host>(
      new Host(*this, simulator_, name, index, clock, core::Rng::Derive(seed_, "wakeup/" + name)));
  Host& result = *host;
  hosts_.push_back(std::move(host));
  hosts_by_name_.emplace(name, &result);
  return result;
}

Host* Network::FindHost(const std::string& name) {
  const auto found = hosts_by_name_.find(name);
  return found == hosts_by_name_.end() ? nullptr : found->second;
}

std::vector<Host*> Network::hosts() {
  std::vector<Host*> result;
  result.reserve(hosts_.size());
  for (const auto& host : hosts_) result.push_back(host.get());
  return result;
}

void Network::SetDefaultLink(const LinkConfig& link) {
  link.Validate();
  default_delay_ms_ = LogNormal::FromMeanStd(link.delay_ms_mean, link.delay_ms_jitter);
  default_link_ = link;
}

const Host& Network::HostOrThrow(const std::string& name) const {
  const auto found = hosts_by_name_.find(name);
  if (found == hosts_by_name_.end()) {
    throw std::invalid_argument("netsim::Network: unknown host " + name);
  }
  return *found->second;
}

void Network::SetLink(const std::string& from_host, const std::string& to_host,
                      const LinkConfig& link) {
  link.Validate();
  const Host& from = HostOrThrow(from_host);
  const Host& to = HostOrThrow(to_host);
  Link& state = LinkBetween(from, to);
  state.delay_ms = LogNormal::FromMeanStd(link.delay_ms_mean, link.delay_ms_jitter);
  state.config = link;
  state.configured = true;
}

LinkConfig Network::link(const std::string& from_host, const std::string& to_host) const {
  const Host& from = HostOrThrow(from_host);
  const Host& to = HostOrThrow(to_host);
  const auto found = links_.find(LinkKey(from.index_, to.index_));
  return found != links_.end() && found->second.configured ? found->second.config : default_link_;
}

Network::Link& Network::LinkBetween(const Host& from, const Host& to) {
  const std::uint64_t key = LinkKey(from.index_, to.index_);
  auto found = links_.find(key);
  if (found == links_.end()) {
    // Its random stream depends only on the seed and the two names.
    found = links_
                .emplace(key, Link{core::Rng::Derive(seed_, "link/" + from.name_ + "->" + to.name_),
                                   false, LinkConfig{}, LogNormal{}, 0})
                .first;
  }
  return found->second;
}

bool Network::Send(Host& from, std::uint16_t from_port, const core::Endpoint& destination,
                   std::span<const std::uint8_t> payload) {
  // Refused outright: too large, or no such host.
  if (payload.size() > core::Transport::kMaxPayloadBytes) {
    ++stats_.rejected;
    return false;
  }
  const auto found = hosts_by_name_.find(destination.host);
  if (found == hosts_by_name_.end()) {
    ++stats_.undeliverable;
    ++stats_.unknown_host;
    return false;
  }
  Host& to = *found->second;
  ++stats_.sent;
  // The link decides: queue full, lost, or a delay.
  Link& link = LinkBetween(from, to);
  const LinkConfig& config = link.configured ? link.config : default_link_;
  const LogNormal& delay_ms = link.configured ? link.delay_ms : default_delay_ms_;
  if (link.in_flight >= config.queue_limit) {
    ++stats_.overflow;
    return true;
  }
  if (link.rng.Bernoulli(config.loss_pct * 0.01)) {
    ++stats_.lost;
    return true;
  }
  const core::TimeNs delay_ns = std::llround(delay_ms.Sample(link.rng) * 1e6);
  ++link.in_flight;
  ++in_flight_;
  // Deliver after the delay; the socket is looked up on arrival, like a real host would.
  simulator_.ScheduleAfter(
      delay_ns, [this, link_state = &link, host = &to, port = destination.port,
                 datagram = core::Datagram{
                     core::Endpoint{from.name_, from_port},
                     std::vector<std::uint8_t>(payload.begin(), payload.end()), 0}]() mutable {
        --link_state->in_flight;
        --in_flight_;
        DeliverWhenFree(*host, port, std::move(datagram));
      });
  return true;
}

void Network::DeliverWhenFree(Host& host, std::uint16_t port, core::Datagram datagram) {
  // A host that stamps in its loop takes the datagram only when the loop is free (and stamps
  // it then); otherwise the arrival is the stamp.
  if (host.clock_.config().receive_stamp_in_loop &&
      host.loop_.busy_until_true_ns() > simulator_.now_ns()) {
    simulator_.ScheduleAt(host.loop_.busy_until_true_ns(),
                          [this, h = &host, port, d = std::move(datagram)]() mutable {
                            DeliverWhenFree(*h, port, std::move(d));
                          });
    return;
  }
  HostTransport* transport = host.FindTransport(port);
  if (transport == nullptr || !transport->handler_) {
    ++stats_.undeliverable;
    return;
  }
  ++stats_.delivered;
  datagram.receive_time_ns = host.clock_.NowNs();
  transport->Deliver(datagram);
}

}  // namespace trigait::netsim
