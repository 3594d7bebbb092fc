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

core::ConfigProblems LinkFault::Problems() const {
  core::ConfigCheck check;
  check.Require(end_true_ns > start_true_ns, "end_s", "must be after start_s")
      .Range("good_to_bad_pct", good_to_bad_pct, 0.0, 100.0)
      .Range("bad_to_good_pct", bad_to_good_pct, 0.0, 100.0)
      .Range("loss_good_pct", loss_good_pct, 0.0, 100.0)
      .Range("loss_bad_pct", loss_bad_pct, 0.0, 100.0)
      .Range("duplicate_pct", duplicate_pct, 0.0, 100.0)
      .Range("reorder_pct", reorder_pct, 0.0, 100.0)
      .Range("extra_delay_ms", extra_delay_ms, 0.0, 1e6)
      .Range("rate_kbit_s", rate_kbit_s, 1.0, 1e9)
      .Require(queue_bytes >= 1, "queue_bytes", "must be at least 1")
      .Range("tamper_pct", tamper_pct, 0.0, 100.0)
      .Range("replay_pct", replay_pct, 0.0, 100.0)
      .Range("replay_delay_ms", replay_delay_ms, 0.0, 1e6);
  return check.problems();
}

const char* LinkFaultKindName(LinkFault::Kind kind) {
  switch (kind) {
    case LinkFault::Kind::kPartition:
      return "partition";
    case LinkFault::Kind::kBurstLoss:
      return "burst_loss";
    case LinkFault::Kind::kDuplicate:
      return "duplicate";
    case LinkFault::Kind::kReorder:
      return "reorder";
    case LinkFault::Kind::kBandwidth:
      return "bandwidth";
    case LinkFault::Kind::kTamper:
      return "tamper";
    case LinkFault::Kind::kReplay:
      return "replay";
  }
  return "unknown";
}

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

bool Host::CloseTransport(std::uint16_t port) { return transports_.erase(port) != 0; }

void Host::StepClock(core::TimeNs step_ns) {
  clock_.Step(step_ns);
  loop_.OnClockChanged(step_ns);
}

void Host::SetClockDriftPpm(double drift_ppm) {
  clock_.SetDriftPpm(drift_ppm);
  loop_.OnClockChanged(0);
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
  core::TimeNs delay_ns = std::llround(delay_ms.Sample(link.rng) * 1e6);
  // The faults active now (after the link's own draws, so its random sequence is the same
  // with or without them).
  core::Datagram datagram{core::Endpoint{from.name_, from_port},
                          std::vector<std::uint8_t>(payload.begin(), payload.end()), 0};
  if (!faults_.empty()) {
    const FaultEffects effects = ApplyFaults(from, to, payload.size());
    if (effects.dropped) return true;
    delay_ns += effects.extra_delay_ns;
    if (effects.flipped_bit >= 0 && !datagram.payload.empty()) {
      const auto bit = static_cast<std::size_t>(effects.flipped_bit);
      datagram.payload[bit / 8] ^= static_cast<std::uint8_t>(1U << (bit % 8));
    }
    for (const core::TimeNs copy_extra_ns : effects.copy_delays_ns) {
      // A copy travels on its own (its delay drawn from the link's fault stream).
      ++stats_.duplicated;
      FaultLinkState& state = FaultStateOf(faults_.size(), from, to);
      const core::TimeNs copy_delay_ns =
          std::llround(delay_ms.Sample(state.rng) * 1e6) + copy_extra_ns;
      ScheduleDelivery(link, to, destination.port, datagram, copy_delay_ns);
    }
  }
  ScheduleDelivery(link, to, destination.port, std::move(datagram), delay_ns);
  return true;
}

void Network::ScheduleDelivery(Link& link, Host& to, std::uint16_t port, core::Datagram datagram,
                               core::TimeNs delay_ns) {
  ++link.in_flight;
  ++in_flight_;
  // Deliver after the delay; the socket is looked up on arrival, like a real host would.
  simulator_.ScheduleAfter(delay_ns, [this, link_state = &link, host = &to, port,
                                      datagram = std::move(datagram)]() mutable {
    --link_state->in_flight;
    --in_flight_;
    DeliverWhenFree(*host, port, std::move(datagram));
  });
}

std::size_t Network::AddFault(const LinkFault& fault) {
  core::ThrowIfInvalid(std::string("netsim fault ") + LinkFaultKindName(fault.kind),
                       fault.Problems());
  if (!fault.host.empty()) HostOrThrow(fault.host);
  faults_.push_back(fault);
  fault_stats_.emplace_back();
  return faults_.size() - 1;
}

Network::FaultLinkState& Network::FaultStateOf(std::size_t fault, const Host& from,
                                               const Host& to) {
  const std::uint64_t key = LinkKey(from.index_, to.index_);
  auto found = fault_links_.find({fault, key});
  if (found == fault_links_.end()) {
    // Its own stream per fault and link (index faults_.size(): the duplicates' delays).
    const std::string name = "fault/" + std::to_string(fault) + "/" + from.name_ + "->" + to.name_;
    found = fault_links_
                .emplace(std::make_pair(fault, key),
                         FaultLinkState{core::Rng::Derive(seed_, name), false, 0})
                .first;
  }
  return found->second;
}

Network::FaultEffects Network::ApplyFaults(const Host& from, const Host& to, std::size_t bytes) {
  FaultEffects effects;
  const core::TimeNs now = simulator_.now_ns();
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const LinkFault& fault = faults_[i];
    if (now < fault.start_true_ns || now >= fault.end_true_ns) continue;
    if (!fault.host.empty() && fault.host != from.name_ && fault.host != to.name_) continue;
    FaultStats& counts = fault_stats_[i];
    ++counts.seen;
    FaultLinkState& state = FaultStateOf(i, from, to);
    switch (fault.kind) {
      case LinkFault::Kind::kPartition:
        ++counts.dropped;
        ++stats_.partitioned;
        effects.dropped = true;
        return effects;
      case LinkFault::Kind::kBurstLoss: {
        // Step the chain, then lose by the state's loss rate.
        state.bad = state.bad ? !state.rng.Bernoulli(fault.bad_to_good_pct * 0.01)
                              : state.rng.Bernoulli(fault.good_to_bad_pct * 0.01);
        const double loss_pct = state.bad ? fault.loss_bad_pct : fault.loss_good_pct;
        if (state.rng.Bernoulli(loss_pct * 0.01)) {
          ++counts.dropped;
          ++stats_.burst_lost;
          effects.dropped = true;
          return effects;
        }
        break;
      }
      case LinkFault::Kind::kDuplicate:
        if (state.rng.Bernoulli(fault.duplicate_pct * 0.01)) {
          ++counts.duplicated;
          effects.copy_delays_ns.push_back(0);
        }
        break;
      case LinkFault::Kind::kReplay:
        if (state.rng.Bernoulli(fault.replay_pct * 0.01)) {
          ++counts.duplicated;
          effects.copy_delays_ns.push_back(core::MsToNs(fault.replay_delay_ms));
        }
        break;
      case LinkFault::Kind::kTamper:
        if (bytes > 0 && state.rng.Bernoulli(fault.tamper_pct * 0.01)) {
          ++counts.tampered;
          effects.flipped_bit = static_cast<std::int64_t>(state.rng.NextU64() % (bytes * 8));
        }
        break;
      case LinkFault::Kind::kReorder:
        if (state.rng.Bernoulli(fault.reorder_pct * 0.01)) {
          ++counts.delayed;
          ++stats_.fault_delayed;
          effects.extra_delay_ns += core::MsToNs(fault.extra_delay_ms);
        }
        break;
      case LinkFault::Kind::kBandwidth: {
        // FIFO serialization: the datagram leaves when the ones before it have, taking
        // bytes * 8 / rate; a backlog beyond the queue's bytes drops it.
        const double bits_per_ns = fault.rate_kbit_s * 1e3 * 1e-9;
        const core::TimeNs backlog_ns = std::max<core::TimeNs>(0, state.busy_until_ns - now);
        const double backlog_bytes = static_cast<double>(backlog_ns) * bits_per_ns / 8.0;
        if (backlog_bytes + static_cast<double>(bytes) > static_cast<double>(fault.queue_bytes)) {
          ++counts.dropped;
          ++stats_.overflow;
          effects.dropped = true;
          return effects;
        }
        const auto transmit_ns =
            static_cast<core::TimeNs>(std::ceil(static_cast<double>(bytes) * 8.0 / bits_per_ns));
        state.busy_until_ns = now + backlog_ns + transmit_ns;
        ++counts.delayed;
        ++stats_.fault_delayed;
        effects.extra_delay_ns += backlog_ns + transmit_ns;
        break;
      }
    }
  }
  return effects;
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
