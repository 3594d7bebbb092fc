#include "harness/relay.h"

#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "core/os/poll_event_loop.h"
#include "core/os/steady_clock.h"
#include "core/os/udp_transport.h"
#include "harness/fault_run.h"
#include "harness/results.h"
#include "netsim/network.h"
#include "netsim/simulator.h"

namespace trigait::harness {
namespace {

// The port every netsim socket of the relay uses (netsim's hosts are the relay's own).
constexpr std::uint16_t kRelayPort = 1;
constexpr char kServerHost[] = "server";

// One client as the relay sees it: its netsim host (named after its sensor), its address, and
// the relay's real socket toward the server on its behalf (so the server answers that socket).
struct Peer {
  std::string name;
  core::Endpoint client;
  std::uint64_t from_client = 0;  // datagrams the client sent to the relay
  std::uint64_t to_client = 0;    // and the relay delivered to it
  core::Transport* netsim_socket = nullptr;
  std::unique_ptr<core::os::UdpTransport> upstream;
};

class Relay {
 public:
  Relay(const Scenario& scenario, const RelayOptions& options, core::os::PollEventLoop& loop)
      : options_(options),
        loop_(loop),
        network_(simulator_, scenario.seed),
        listen_socket_(loop, options.listen, 1 << 20) {
    network_.SetDefaultLink(scenario.link);
    netsim::Host& server = network_.AddHost(kServerHost, netsim::ClockConfig{});
    server_side_ = &server.OpenTransport(kRelayPort);
    // Datagrams that crossed the simulated network toward the server: on to the real one, from
    // the peer's own upstream socket.
    server_side_->SetReceiveHandler([this](const core::Datagram& datagram) {
      const auto found = peers_by_name_.find(datagram.source.host);
      if (found == peers_by_name_.end()) return;
      if (found->second->upstream->SendTo(options_.server, datagram.payload)) ++to_server_;
    });
    // The scenario's sensors first, so the faults can name them.
    for (const SensorSetup& sensor : scenario.sensors) {
      if (sensor.address.port != 0) AddPeer(sensor.placement.name, sensor.address);
    }
    for (const FaultSpec& fault : scenario.faults) {
      const netsim::LinkFault link = NetworkFaultOf(fault);
      if (!link.host.empty() && network_.FindHost(link.host) == nullptr) {
        throw ScenarioError(scenario.source_path, fault.line, "faults",
                            "the relay knows no host '" + link.host +
                                "': give the sensor an address (rig.sensors[i].address) and "
                                "start its client there");
      }
      network_.AddFault(link);
    }
    // From the clients: into the simulated network at this instant.
    listen_socket_.SetReceiveHandler([this](const core::Datagram& datagram) {
      Advance();
      Peer& peer = PeerFor(datagram.source);
      peer.netsim_socket->SendTo({kServerHost, kRelayPort}, datagram.payload);
      ++from_clients_;
      ++peer.from_client;
      Rearm();
    });
    start_ns_ = loop_.clock().NowNs();
  }

  void Run(double duration_s) {
    loop_.RunUntil(start_ns_ + core::SecondsToNs(duration_s));
    Advance();
  }

  nlohmann::json Report() const {
    const netsim::Network::Stats s = network_.stats();
    nlohmann::json report = {{"from_clients", from_clients_},
                             {"from_server", from_server_},
                             {"to_server", to_server_},
                             {"to_clients", to_clients_},
                             {"network",
                              {{"sent", s.sent},
                               {"delivered", s.delivered},
                               {"lost", s.lost},
                               {"burst_lost", s.burst_lost},
                               {"partitioned", s.partitioned},
                               {"duplicated", s.duplicated},
                               {"overflow", s.overflow},
                               {"fault_delayed", s.fault_delayed},
                               {"undeliverable", s.undeliverable},
                               {"in_flight", network_.in_flight()}}}};
    nlohmann::json faults = nlohmann::json::array();
    for (std::size_t i = 0; i < network_.faults().size(); ++i) {
      const netsim::LinkFault& fault = network_.faults()[i];
      const netsim::Network::FaultStats f = network_.fault_stats(i);
      faults.push_back({{"kind", netsim::LinkFaultKindName(fault.kind)},
                        {"host", fault.host},
                        {"start_s", core::NsToSeconds(fault.start_true_ns)},
                        {"end_s", core::NsToSeconds(fault.end_true_ns)},
                        {"seen", f.seen},
                        {"dropped", f.dropped},
                        {"duplicated", f.duplicated},
                        {"delayed", f.delayed},
                        {"tampered", f.tampered}});
    }
    report["faults"] = faults;
    nlohmann::json peers = nlohmann::json::object();
    for (const auto& [name, peer] : peers_by_name_) {
      peers[name] = {{"address", peer->client.ToString()},
                     {"from_client", peer->from_client},
                     {"to_client", peer->to_client}};
    }
    report["peers"] = peers;
    return report;
  }

 private:
  // The simulated network up to now (its true time is the relay's time since its start).
  void Advance() {
    simulator_.RunUntil(std::max<core::TimeNs>(0, loop_.clock().NowNs() - start_ns_));
  }

  // A timer at the simulated network's next event (a delivery), if any.
  void Rearm() {
    const std::optional<core::TimeNs> next = simulator_.next_event_time_ns();
    if (!next) return;
    if (timer_ != 0 && *next >= armed_ns_) return;  // an earlier one is armed
    if (timer_ != 0) loop_.Cancel(timer_);
    armed_ns_ = *next;
    timer_ = loop_.CallAt(start_ns_ + *next, [this] {
      timer_ = 0;
      Advance();
      Rearm();
    });
  }

  Peer& AddPeer(const std::string& name, const core::Endpoint& client) {
    auto peer = std::make_unique<Peer>();
    peer->name = name;
    peer->client = client;
    netsim::Host& host = network_.AddHost(name, netsim::ClockConfig{});
    peer->netsim_socket = &host.OpenTransport(kRelayPort);
    // Datagrams that crossed the simulated network toward the client: out of the listen socket.
    peer->netsim_socket->SetReceiveHandler([this, p = peer.get()](const core::Datagram& d) {
      if (listen_socket_.SendTo(p->client, d.payload)) {
        ++to_clients_;
        ++p->to_client;
      }
    });
    peer->upstream = std::make_unique<core::os::UdpTransport>(
        loop_, core::Endpoint{options_.listen.host, 0}, 1 << 20);
    // The server's answers to this client: into the simulated network now.
    peer->upstream->SetReceiveHandler([this, p = peer.get()](const core::Datagram& d) {
      Advance();
      server_side_->SendTo({p->name, kRelayPort}, d.payload);
      ++from_server_;
      Rearm();
    });
    Peer& result = *peer;
    peers_by_name_[name] = &result;
    peers_by_client_[client] = std::move(peer);
    return result;
  }

  Peer& PeerFor(const core::Endpoint& client) {
    const auto found = peers_by_client_.find(client);
    if (found != peers_by_client_.end()) return *found->second;
    return AddPeer("peer" + std::to_string(peers_by_client_.size() + 1), client);
  }

  RelayOptions options_;
  core::os::PollEventLoop& loop_;
  netsim::Simulator simulator_;
  netsim::Network network_;
  core::os::UdpTransport listen_socket_;
  core::Transport* server_side_ = nullptr;
  std::map<core::Endpoint, std::unique_ptr<Peer>> peers_by_client_;
  std::map<std::string, Peer*> peers_by_name_;
  core::TimeNs start_ns_ = 0;
  core::TimerId timer_ = 0;
  core::TimeNs armed_ns_ = 0;
  std::uint64_t from_clients_ = 0;
  std::uint64_t from_server_ = 0;
  std::uint64_t to_server_ = 0;
  std::uint64_t to_clients_ = 0;
};

}  // namespace

int RunRelay(const Scenario& scenario, const RelayOptions& options) {
  // Only what a link can do: the rest needs the simulated world.
  for (const FaultSpec& fault : scenario.faults) {
    if (!fault.IsNetworkFault()) {
      throw ScenarioError(scenario.source_path, fault.line, "faults",
                          std::string("the relay applies network faults only; a ") +
                              FaultKindName(fault.kind) + " fault needs a simulated run");
    }
  }
  core::os::PollEventLoop loop;
  loop.EnableSignalStop();
  Relay relay(scenario, options, loop);
  std::cout << "trigait relay on " << options.listen.ToString() << " -> "
            << options.server.ToString() << " for " << options.duration_s << " s" << std::endl;
  relay.Run(options.duration_s);
  const nlohmann::json report = relay.Report();
  std::cout << "relay: " << report["from_clients"] << " datagrams from clients, "
            << report["from_server"] << " from the server; lost " << report["network"]["lost"]
            << ", burst lost " << report["network"]["burst_lost"] << ", partitioned "
            << report["network"]["partitioned"] << ", duplicated "
            << report["network"]["duplicated"] << std::endl;
  if (!options.out_dir.empty()) {
    WriteFileAtomically(options.out_dir + "/relay.json", report.dump(2) + "\n");
  }
  return 0;
}

}  // namespace trigait::harness
