#pragma once
// Simulated hosts and the network between them. Each Host has its own clock (host_clock.h),
// event loop (host_event_loop.h) and datagram sockets (core::Transport); a Network carries
// datagrams between them over directed links with a sampled one-way delay, loss and a bounded
// number of datagrams in flight.
//   delay ~ LogNormal(delay_ms_mean, delay_ms_jitter)   (see lognormal.h)
//   lost with probability loss_pct / 100, independently per datagram
// Independent delays reorder datagrams whose send times are closer than the jitter, as UDP
// may. Randomness: one core::Rng stream per directed link, "link/<from>-><to>", and per host,
// "wakeup/<host>", derived from the Network's seed, so adding a host or link never changes
// another's numbers.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/event_loop.h"
#include "core/random.h"
#include "core/transport.h"
#include "netsim/host_clock.h"
#include "netsim/host_event_loop.h"
#include "netsim/lognormal.h"
#include "netsim/simulator.h"

namespace trigait::netsim {

/// One direction of a link between two hosts. Plain configuration, every field defaulted.
struct LinkConfig {
  /// One-way delay, log-normal with this mean and std (jitter), in ms. Jitter 0 = constant.
  double delay_ms_mean = 0.2;
  double delay_ms_jitter = 0.05;
  /// Probability in percent (0..100) that a datagram is lost.
  double loss_pct = 0.0;
  /// The most datagrams in flight on this link; a send beyond is dropped (Stats::overflow),
  /// like a full router queue.
  std::size_t queue_limit = 10'000;

  /// Every field finite and in its range; a jitter only with a mean.
  core::ConfigProblems Problems() const;
  /// Throws std::invalid_argument naming the first of Problems().
  void Validate() const;
};

/// A fault on the network for an interval of true time [start, end): the links from and to one
/// host (or every link), as a scenario's `faults:` list names them. Plain configuration.
struct LinkFault {
  enum class Kind {
    kPartition,  ///< every datagram from or to the host is dropped (a pulled cable, a dead port)
    kBurstLoss,  ///< Gilbert-Elliott loss: a two-state Markov chain per link, stepped per datagram
    kDuplicate,  ///< duplicate_pct percent of datagrams arrive twice (each copy its own delay)
    kReorder,    ///< reorder_pct percent are held back by extra_delay_ms (later ones overtake)
    kBandwidth,  ///< the link carries rate_kbit_s; datagrams queue behind each other (FIFO)
    kTamper,     ///< tamper_pct percent have one random bit flipped (a hostile middlebox)
    kReplay,     ///< replay_pct percent are sent again replay_delay_ms later (a capture replayed)
  };
  Kind kind = Kind::kPartition;
  core::TimeNs start_true_ns = 0;
  core::TimeNs end_true_ns = 0;
  /// kBurstLoss (Gilbert 1960, Elliott 1963): per datagram, good -> bad with good_to_bad_pct,
  /// bad -> good with bad_to_good_pct; lost with loss_good_pct in the good state and
  /// loss_bad_pct in the bad one. Mean burst length 100 / bad_to_good_pct datagrams; the
  /// stationary share of the bad state p / (p + r). The chain starts good.
  double good_to_bad_pct = 5.0;
  double bad_to_good_pct = 30.0;
  double loss_good_pct = 0.0;
  double loss_bad_pct = 100.0;
  double duplicate_pct = 10.0;
  double reorder_pct = 10.0;
  double extra_delay_ms = 2.0;
  /// kBandwidth: the link's rate and the bytes its queue holds (a datagram that would exceed it
  /// is dropped as Stats::overflow). Serialization delay = size * 8 / rate.
  double rate_kbit_s = 1000.0;
  std::size_t queue_bytes = 64 * 1024;
  double tamper_pct = 10.0;
  double replay_pct = 10.0;
  double replay_delay_ms = 5.0;
  /// The host whose links (both directions) it affects; empty: every link.
  std::string host;

  /// Every field in range, the interval not empty.
  core::ConfigProblems Problems() const;
};

/// "partition", "burst_loss", "duplicate", "reorder", "bandwidth".
const char* LinkFaultKindName(LinkFault::Kind kind);

class Host;
class Network;

/// A UDP-like socket of a simulated host, bound to one port. Obtained from Host::OpenTransport
/// and owned by the Host. Thread: the simulator's.
class HostTransport final : public core::Transport {
 public:
  /// Sends to {host name, port}. Returns false (and counts Stats::rejected) if the payload is
  /// larger than kMaxPayloadBytes, and false (counting Stats::undeliverable) if no host has
  /// that name. Otherwise true, whatever happens next: the datagram may be lost, dropped by a
  /// full link queue, or find no socket at the port on arrival (Stats::undeliverable), as
  /// with UDP.
  bool SendTo(const core::Endpoint& destination, std::span<const std::uint8_t> payload) override;
  /// Sets the handler called (on delivery, at the arrival's true time) with every datagram.
  /// Datagrams arriving while no handler is set are dropped and counted undeliverable.
  void SetReceiveHandler(std::function<void(const core::Datagram&)> handler) override;
  /// {host name, port}.
  core::Endpoint local_endpoint() const override;

 private:
  friend class Host;
  friend class Network;
  HostTransport(Host& host, std::uint16_t port) : host_(host), port_(port) {}
  // Calls the handler, if any.
  void Deliver(const core::Datagram& datagram);

  Host& host_;
  std::uint16_t port_;
  // Shared so a handler that replaces itself while running stays alive until it returns.
  std::shared_ptr<std::function<void(const core::Datagram&)>> handler_;
};

/// One simulated machine: its clock, its event loop, its sockets. Created by Network::AddHost,
/// owned by the Network (its address never changes).
class Host {
 public:
  /// The first port OpenTransport(0) tries.
  static constexpr std::uint16_t kFirstEphemeralPort = 49152;

  Host(const Host&) = delete;
  Host& operator=(const Host&) = delete;

  const std::string& name() const { return name_; }
  HostClock& clock() { return clock_; }
  const HostClock& clock() const { return clock_; }
  /// Timers on this host's clock, never early.
  core::EventLoop& loop() { return loop_; }
  /// The same loop with its netsim-only counters.
  HostEventLoop& host_loop() { return loop_; }
  /// Opens a socket at {name(), port}; port 0 picks the first free port from
  /// kFirstEphemeralPort up. Throws std::invalid_argument if the port is in use (or no
  /// ephemeral port is free). The reference stays valid as long as the Host.
  core::Transport& OpenTransport(std::uint16_t port);
  /// The socket bound to `port`, or nullptr.
  HostTransport* FindTransport(std::uint16_t port);
  /// Closes the socket at `port` (a process that exits): datagrams to it are undeliverable
  /// from now on, and references to it are invalid. False if none is open there.
  bool CloseTransport(std::uint16_t port);
  /// Sets the clock `step_ns` ahead (negative: back) now and tells the loop
  /// (HostClock::Step, HostEventLoop::OnClockChanged).
  void StepClock(core::TimeNs step_ns);
  /// The clock's frequency error is `drift_ppm` from now on (HostClock::SetDriftPpm).
  void SetClockDriftPpm(double drift_ppm);

 private:
  friend class Network;
  friend class HostTransport;
  Host(Network& network, Simulator& simulator, std::string name, std::uint32_t index,
       const ClockConfig& clock_config, core::Rng wakeup_rng);

  Network& network_;
  std::string name_;
  std::uint32_t index_;
  HostClock clock_;
  HostEventLoop loop_;
  std::unordered_map<std::uint16_t, std::unique_ptr<HostTransport>> transports_;
};

/// The hosts and the links between them. Every ordered pair of hosts (a host and itself
/// included) is connected: by the default link unless SetLink configured that direction.
/// `simulator` must outlive the Network, and the Network must outlive every Run* call of the
/// simulator that could run its events (deliveries and timers capture it).
class Network {
 public:
  /// Counters over all links since construction. Every accepted send (SendTo returned true),
  /// and every copy a duplicate fault made, ends as exactly one of delivered, lost, burst_lost,
  /// partitioned, overflow or undeliverable, or is still in flight:
  ///   sent + duplicated == delivered + lost + burst_lost + partitioned + overflow
  ///                        + (undeliverable - unknown_host) + in_flight().
  struct Stats {
    std::uint64_t sent = 0;           ///< sends accepted (SendTo returned true)
    std::uint64_t delivered = 0;      ///< handed to a receive handler
    std::uint64_t lost = 0;           ///< dropped by the link's loss model
    std::uint64_t undeliverable = 0;  ///< unknown host (SendTo false) or no socket/handler
    std::uint64_t overflow = 0;       ///< dropped because the link's queue was full
    std::uint64_t rejected = 0;       ///< payload too large (SendTo false)
    std::uint64_t unknown_host = 0;   ///< the part of undeliverable refused at SendTo
    std::uint64_t burst_lost = 0;     ///< dropped by a burst-loss fault
    std::uint64_t partitioned = 0;    ///< dropped by a partition fault
    std::uint64_t duplicated = 0;     ///< extra copies a duplicate fault made
    std::uint64_t fault_delayed = 0;  ///< held back by a reorder or bandwidth fault
  };
  /// What one fault did to the datagrams it saw.
  struct FaultStats {
    std::uint64_t seen = 0;        ///< datagrams on its links while it was active
    std::uint64_t dropped = 0;     ///< lost, partitioned or over its queue
    std::uint64_t duplicated = 0;  ///< copies made (duplicate, replay)
    std::uint64_t delayed = 0;
    std::uint64_t tampered = 0;
  };

  /// All randomness of the network derives from `seed`.
  Network(Simulator& simulator, std::uint64_t seed);
  Network(const Network&) = delete;
  Network& operator=(const Network&) = delete;

  /// Adds a host. Throws std::invalid_argument if the name is empty or taken, or the clock
  /// configuration is invalid.
  Host& AddHost(const std::string& name, const ClockConfig& clock);
  /// The host of that name, or nullptr.
  Host* FindHost(const std::string& name);
  /// Hosts in the order they were added.
  std::vector<Host*> hosts();

  /// The link every direction uses unless SetLink configured it. Throws std::invalid_argument
  /// on an invalid configuration.
  void SetDefaultLink(const LinkConfig& link);
  /// Configures the direction from_host -> to_host only (both must exist; throws
  /// std::invalid_argument otherwise or on an invalid configuration). Applies to datagrams sent
  /// from now on.
  void SetLink(const std::string& from_host, const std::string& to_host, const LinkConfig& link);
  /// The configuration the direction from_host -> to_host uses (throws if a host is unknown).
  LinkConfig link(const std::string& from_host, const std::string& to_host) const;

  /// Adds a fault (its host must exist, unless empty). Returns its index for fault_stats().
  /// Throws std::invalid_argument for a fault with Problems() or an unknown host.
  std::size_t AddFault(const LinkFault& fault);
  const std::vector<LinkFault>& faults() const { return faults_; }
  FaultStats fault_stats(std::size_t index) const { return fault_stats_.at(index); }

  Stats stats() const { return stats_; }
  /// Datagrams sent and not yet delivered or dropped.
  std::uint64_t in_flight() const { return in_flight_; }
  Simulator& simulator() { return simulator_; }
  std::uint64_t seed() const { return seed_; }

 private:
  friend class HostTransport;
  // Hands `datagram` to the socket at `port` of `host` (or counts it undeliverable), stamped
  // now; for a host that stamps in its loop, once its loop is free.
  void DeliverWhenFree(Host& host, std::uint16_t port, core::Datagram datagram);
  // The state of one direction; created on first use, never moved (unordered_map nodes).
  struct Link {
    core::Rng rng;
    bool configured = false;  // false: uses the default link
    LinkConfig config;
    LogNormal delay_ms;
    std::size_t in_flight = 0;
  };

  static std::uint64_t LinkKey(std::uint32_t from, std::uint32_t to) {
    return (static_cast<std::uint64_t>(from) << 32) | to;
  }
  const Host& HostOrThrow(const std::string& name) const;
  Link& LinkBetween(const Host& from, const Host& to);
  // The state one fault keeps per link: its random stream, the Gilbert-Elliott state, when
  // the bandwidth-limited link is free again (true time).
  struct FaultLinkState {
    core::Rng rng;
    bool bad = false;
    core::TimeNs busy_until_ns = 0;
  };
  FaultLinkState& FaultStateOf(std::size_t fault, const Host& from, const Host& to);
  // What the active faults do to one datagram: dropped, delayed, copied (each copy's extra
  // delay: 0 for a duplicate, the replay's delay for a replay), a bit flipped.
  struct FaultEffects {
    bool dropped = false;
    core::TimeNs extra_delay_ns = 0;
    std::vector<core::TimeNs> copy_delays_ns;
    std::int64_t flipped_bit = -1;
  };
  FaultEffects ApplyFaults(const Host& from, const Host& to, std::size_t bytes);
  // Schedules the delivery of one copy after `delay_ns`.
  void ScheduleDelivery(Link& link, Host& to, std::uint16_t port, core::Datagram datagram,
                        core::TimeNs delay_ns);
  bool Send(Host& from, std::uint16_t from_port, const core::Endpoint& destination,
            std::span<const std::uint8_t> payload);

  Simulator& simulator_;
  std::uint64_t seed_;
  std::vector<std::unique_ptr<Host>> hosts_;
  std::unordered_map<std::string, Host*> hosts_by_name_;
  LinkConfig default_link_;
  LogNormal default_delay_ms_;
  std::unordered_map<std::uint64_t, Link> links_;
  Stats stats_;
  std::uint64_t in_flight_ = 0;
  std::vector<LinkFault> faults_;
  std::vector<FaultStats> fault_stats_;
  // (fault index, link key) -> state; std::map: few entries, stable references.
  std::map<std::pair<std::size_t, std::uint64_t>, FaultLinkState> fault_links_;
};

}  // namespace trigait::netsim
