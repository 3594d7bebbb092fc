#pragma once
// trigait relay: a userspace UDP relay for live runs between real processes (netem is not
// available on every kernel). Clients send to the relay as if it were the server; the relay
// carries each datagram, both ways, through netsim's own link model and faults (the same code
// and the same seeded draws as a simulated run: a netsim::Network driven in real time), then
// on to the real server or back to the client. The scenario gives the seed, network.link and
// the network kinds of faults: (their times from the relay's start); each sensor's host in the
// relay is the one whose scenario address (rig.sensors[i].address) a datagram comes from.
#include <string>

#include "core/transport.h"
#include "harness/scenario.h"

namespace trigait::harness {

struct RelayOptions {
  /// Where the relay listens for the clients (their --server).
  core::Endpoint listen;
  /// The real server.
  core::Endpoint server;
  double duration_s = 10.0;
  /// relay.json goes here ("" : none).
  std::string out_dir;
};

/// Runs the relay for options.duration_s (or until SIGINT/SIGTERM), then prints and writes
/// what it did: datagrams each way, lost, partitioned, per fault. Returns the exit status.
/// Throws ScenarioError for a fault the relay cannot apply (a clock, client or sensor fault, an
/// attack: those are for simulated runs).
int RunRelay(const Scenario& scenario, const RelayOptions& options);

}  // namespace trigait::harness
