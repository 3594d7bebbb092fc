#pragma once
// The faults of a scenario (`faults:`, harness/scenario.h) in a simulated run: FaultInjector
// puts each into the network, a host's clock, a client or a sensor at its time; FaultMonitor
// watches the server's receptions and says, per fault, what it did and when the rig was back to
// full fusion (results.json `faults`; docs/reliability.md).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "harness/scenario.h"
#include "netsim/network.h"
#include "rig/datagram_auth.h"
#include "rig/schedule.h"
#include "rig/server.h"

namespace trigait::harness {

/// What one fault did, and how the rig came back.
struct FaultRecord {
  std::string kind;
  std::string host;  ///< "" for every link
  double start_s = 0.0;
  double end_s = 0.0;
  /// The run reached the fault's start (a shortened run may not).
  bool reached = false;
  /// Full fusion: a cycle with an accepted measurement from every sensor. The cycles from the
  /// one the fault ended in (an instantaneous fault: the one it happened in) to the first with
  /// full fusion; -1 if none came before the run ended.
  int recovered_after_cycles = -1;
  /// Cycles without full fusion from the one the fault began in to the recovery, and the
  /// measurements they missed.
  std::uint64_t cycles_incomplete = 0;
  std::uint64_t measurements_missing = 0;
  /// A fault on a sensor's host: its measurements the server accepted from the fault's start
  /// to its end, and from its start to 5 s after its end the largest |arrival - send stamp|
  /// (server clock minus the client's synchronized clock: one-way delay plus the client's
  /// sync error), ms: a client out of sync that sent would show here.
  std::uint64_t accepted_during = 0;
  double max_send_clock_error_ms = 0.0;
  /// The network kinds: what the fault did to the datagrams on its links.
  bool has_network = false;
  netsim::Network::FaultStats network;
};

/// Collects per-cycle completeness from the server's reception records. Thread: the
/// simulation's.
class FaultMonitor {
 public:
  /// `server_cycle_at_true` maps a true time to the server's cycle then.
  FaultMonitor(const std::vector<FaultSpec>& faults, std::vector<std::string> sensor_names,
               std::function<std::int64_t(core::TimeNs)> server_cycle_at_true);

  /// An accepted measurement arrived (server.on_reception) at true time `true_ns`.
  void OnReception(const rig::ReceptionRecord& record, core::TimeNs true_ns);
  /// The records, once the run ended at true time `end_true_ns` (its last cycle fused
  /// `last_fused_cycle`); network stats from `network` (faults added in the scenario's order
  /// by FaultInjector, whose indices are `network_fault_index`, -1 for other kinds).
  std::vector<FaultRecord> Finish(core::TimeNs end_true_ns, std::int64_t last_fused_cycle,
                                  const netsim::Network& network,
                                  const std::vector<int>& network_fault_index) const;

 private:
  std::vector<FaultSpec> faults_;
  std::vector<std::string> sensor_names_;
  std::function<std::int64_t(core::TimeNs)> cycle_at_;
  // Per cycle, a bit per sensor that delivered.
  std::map<std::int64_t, std::uint64_t> delivered_;
  // Per fault: measurements from its host accepted during it, and the largest stamp error.
  std::vector<std::uint64_t> accepted_during_;
  std::vector<double> max_send_error_ms_;
};

/// Puts `scenario.faults` into a run: the network kinds into `network` now (their intervals in
/// true time), the others as simulator events that call the given actions. Returns, per fault,
/// its index in network.faults() or -1.
struct FaultActions {
  std::function<void(int sensor)> crash_client;
  std::function<void(int sensor)> restart_client;
};
/// What an attacker (spoof, sync_flood) needs: where the server is, its schedule and clock
/// (an attacker on the LAN learns both from the traffic), and what it sent per fault.
struct AttackContext {
  core::Endpoint server;
  const rig::Schedule* schedule = nullptr;
  const netsim::HostClock* server_clock = nullptr;
  /// Per fault: the attacker's datagrams (filled in as it sends).
  std::vector<std::uint64_t> sent;
  /// The attacker's own key (with a rig that authenticates; not the rig's).
  std::optional<rig::DatagramAuth> attacker_key;
  /// The attackers' send functions (kept alive for the run).
  std::vector<std::shared_ptr<std::function<void()>>> senders;
};
/// `attack` must outlive the run; the attacker is a host "attacker" added to `network` when a
/// scenario has attacks. Its datagrams are sealed with a key of its own (not the rig's) when
/// the rig authenticates, plain when not.
std::vector<int> InjectFaults(const Scenario& scenario, netsim::Network& network,
                              const FaultActions& actions, AttackContext& attack);

/// A network fault (FaultSpec::IsNetworkFault) as netsim applies it: its kind, parameters,
/// host and interval (true time from the run's or the relay's start).
netsim::LinkFault NetworkFaultOf(const FaultSpec& fault);

/// The outages of sensor `name` (sensor_outage faults), in true ns.
std::vector<std::pair<core::TimeNs, core::TimeNs>> SensorOutages(const Scenario& scenario,
                                                                 const std::string& name);

}  // namespace trigait::harness
