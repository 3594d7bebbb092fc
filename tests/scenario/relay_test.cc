// trigait relay end to end, in real time: the production server and three clients as separate
// processes over loopback, every datagram through the relay, which applies netsim's link model
// and faults (harness/relay.h). Runs alone (RUN_SERIAL). It checks what the rig must do at any
// load: every loss and fault is counted, the partitioned client is back within a few cycles,
// and with keys every forged, tampered and replayed datagram is rejected by its reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "scenario_test_util.h"

namespace {

using trigait_test::CommandResult;
using trigait_test::FreeLoopbackPort;
using trigait_test::OutDir;
using trigait_test::ReadCsv;
using trigait_test::ReadJson;
using trigait_test::RunShell;
using trigait_test::Scenario;

const char* const kSensors[] = {"k1", "k2", "k3"};

// ideal.yaml with small images (the processes and sockets are under test, not the rendering),
// the LAN scenarios' sync, each client at a fixed address (the relay names hosts by them), and
// `extra` settings.
std::string ScenarioArguments(const std::vector<int>& client_ports, const std::string& extra) {
  std::ostringstream text;
  text << trigait_test::SmallImageIdealScenario();
  for (int k = 0; k < 3; ++k) {
    text << " --set 'rig.sensors[" << k
         << "].address=127.0.0.1:" << client_ports[static_cast<std::size_t>(k)] << "'";
  }
  text << " --set 'sync={burst_count: 100, burst_interval_ms: 10, poll_interval_s: 0.05, "
          "window_size: 512}' "
       << extra;
  return text.str();
}

// Free loopback ports, distinct.
std::vector<int> FreePorts(int count) {
  std::vector<int> ports;
  while (static_cast<int>(ports.size()) < count) {
    const int port = FreeLoopbackPort();
    if (port != 0 && std::find(ports.begin(), ports.end(), port) == ports.end()) {
      ports.push_back(port);
    }
  }
  return ports;
}

// The numbers a client printed at its end.
struct ClientLine {
  std::int64_t sent = -1, sync_replies = -1, sync_requests = -1, unauthenticated = -1,
               replayed = -1;
};
std::map<std::string, ClientLine> ClientLines(const std::string& output) {
  std::map<std::string, ClientLine> lines;
  const std::regex line(
      R"(client (k[0-9]+): sent ([0-9]+) measurements, ([0-9]+) sync replies, [0-9]+ frames )"
      R"(rendered; ([0-9]+) sync requests, rejected ([0-9]+) unauthenticated, ([0-9]+) replayed)");
  for (auto it = std::sregex_iterator(output.begin(), output.end(), line);
       it != std::sregex_iterator(); ++it) {
    lines[(*it)[1].str()] = {std::stoll((*it)[2].str()), std::stoll((*it)[3].str()),
                             std::stoll((*it)[4].str()), std::stoll((*it)[5].str()),
                             std::stoll((*it)[6].str())};
  }
  return lines;
}

// Server, relay and clients; the server outlives the relay, which outlives the clients, so
// every datagram a client sent has gone through before anyone stops. `client_keys` gives each
// client's --key-file (empty: none).
CommandResult RunThroughRelay(const std::string& out, const std::string& scenario, int server_port,
                              int relay_port, const std::string& server_key,
                              const std::map<std::string, std::string>& client_keys) {
  const std::string server = "127.0.0.1:" + std::to_string(server_port);
  const std::string relay = "127.0.0.1:" + std::to_string(relay_port);
  std::ostringstream command;
  command << "(" << TRIGAIT_BINARY << " server --scenario " << scenario << " --out " << out
          << "/server --duration 10 --listen " << server << server_key << " &";
  command << " " << TRIGAIT_BINARY << " relay --scenario " << scenario << " --listen " << relay
          << " --server " << server << " --duration 9 --out " << out << " &";
  command << " sleep 0.5;";
  for (const char* sensor : kSensors) {
    const auto key = client_keys.find(sensor);
    command << " " << TRIGAIT_BINARY << " client --scenario " << scenario << " --sensor " << sensor
            << " --server " << relay << " --duration 7"
            << (key == client_keys.end() ? "" : key->second) << " &";
  }
  command << " wait)";
  return RunShell(command.str());
}

TEST(RelayTest, LossAndAPartitionAreCountedAndTheClientComesBack) {
  const std::string out = OutDir("relay_loss");
  const std::vector<int> ports = FreePorts(5);
  // 1 ms each way, 10 % loss, and k2 cut off from 3 s to 5 s of the relay's time.
  const std::string scenario = ScenarioArguments(
      {ports[2], ports[3], ports[4]},
      "--set 'network.link={delay_ms_mean: 1.0, delay_ms_jitter: 0.2, loss_pct: 10}' "
      "--set 'faults=[{kind: partition, host: k2, start_s: 3, end_s: 5}]'");
  const CommandResult run = RunThroughRelay(out, scenario, ports[0], ports[1], "", {});
  const nlohmann::json relay = ReadJson(out + "/relay.json");
  const nlohmann::json results = ReadJson(out + "/server/results.json");
  ASSERT_TRUE(relay.contains("network")) << run.output;
  ASSERT_TRUE(results.contains("server")) << run.output;
  const auto& network = relay["network"];
  // The loss: 10 % of what went through (binomial over ~1500: std 0.8 points; bound 4 std).
  const double sent = network["sent"].get<double>();
  ASSERT_GT(sent, 1000.0) << run.output;
  EXPECT_NEAR(network["lost"].get<double>() / sent, 0.10, 0.03) << relay.dump(2);
  // The partition dropped k2's traffic both ways (20 sync exchanges a second, and measurements).
  EXPECT_GT(relay["faults"][0]["dropped"].get<int>(), 40) << relay.dump(2);
  // Every datagram the relay handed the server, the server counted (loopback loses none).
  EXPECT_EQ(results["server"]["received"].get<std::int64_t>(),
            relay["to_server"].get<std::int64_t>())
      << run.output;
  // k2's measurements stop for the partition and come back: the longest gap between two of
  // them is the partition's 2 s plus at most 6 cycles of 60 ms (the ones around it, and a few
  // lost to the 10 % loss: three in a row once in a thousand).
  std::vector<double> k2_times;
  for (const auto& row : ReadCsv(out + "/server/timing.csv")) {
    if (row.at("sensor") == "k2") k2_times.push_back(std::stod(row.at("receive_time_s")));
  }
  ASSERT_GT(k2_times.size(), 20u) << run.output;
  double longest_gap_s = 0.0;
  for (std::size_t i = 1; i < k2_times.size(); ++i) {
    longest_gap_s = std::max(longest_gap_s, k2_times[i] - k2_times[i - 1]);
  }
  EXPECT_GE(longest_gap_s, 1.9) << run.output;
  EXPECT_LE(longest_gap_s, 2.0 + 6 * 0.06) << run.output;
  // And the cycles were fused from all three before and after.
  EXPECT_GT(results["fused"]["hip_left"].get<int>(), 20) << run.output;
  std::cout << "relay: sent " << sent << ", lost " << network["lost"] << ", partitioned "
            << network["partitioned"] << "; k2's longest gap " << longest_gap_s << " s\n";
}

TEST(RelayTest, WithKeysForgedTamperedAndReplayedDatagramsAreRejectedByReason) {
  const std::string out = OutDir("relay_keys");
  const std::vector<int> ports = FreePorts(5);
  // The rig's key for the server, k1 and k2; k3 holds another (a sender with a wrong key).
  std::filesystem::create_directories(out);
  const std::string key = out + "/rig.key";
  const std::string wrong_key = out + "/wrong.key";
  ASSERT_EQ(RunShell(std::string(TRIGAIT_BINARY) + " keygen " + key).exit_status, 0);
  ASSERT_EQ(RunShell(std::string(TRIGAIT_BINARY) + " keygen " + wrong_key).exit_status, 0);
  // No loss: every datagram is accounted for exactly. The relay flips a bit in a fifth of k1's
  // datagrams and sends a fifth of k2's again 5 ms later.
  const std::string scenario = ScenarioArguments(
      {ports[2], ports[3], ports[4]},
      "--set 'network.link={delay_ms_mean: 0.5, delay_ms_jitter: 0.1, loss_pct: 0}' "
      "--set 'faults=[{kind: tamper, host: k1, start_s: 1, end_s: 6, tamper_pct: 20}, "
      "{kind: replay, host: k2, start_s: 1, end_s: 6, replay_pct: 20, replay_delay_ms: 5}]'");
  const CommandResult run = RunThroughRelay(out, scenario, ports[0], ports[1], " --key-file " + key,
                                            {{"k1", " --key-file " + key},
                                             {"k2", " --key-file " + key},
                                             {"k3", " --key-file " + wrong_key}});
  const nlohmann::json relay = ReadJson(out + "/relay.json");
  const nlohmann::json results = ReadJson(out + "/server/results.json");
  ASSERT_TRUE(relay.contains("faults")) << run.output;
  ASSERT_TRUE(results.contains("server")) << run.output;
  const auto clients = ClientLines(run.output);
  ASSERT_EQ(clients.size(), 3u) << run.output;
  const auto& server = results["server"];
  const auto count = [](const nlohmann::json& value) { return value.get<std::int64_t>(); };
  // k3's key is not the rig's: it never synchronizes (no answer), sends no measurement, and
  // every one of its requests is rejected unauthenticated.
  EXPECT_EQ(clients.at("k3").sent, 0) << run.output;
  EXPECT_EQ(clients.at("k3").sync_replies, 0) << run.output;
  const std::int64_t k3_datagrams = count(relay["peers"]["k3"]["from_client"]);
  EXPECT_GT(k3_datagrams, 100) << run.output;
  // A tampered datagram fails its tag wherever it arrives: at the server, or at k1 (an answer).
  const std::int64_t tampered = count(relay["faults"][0]["tampered"]);
  EXPECT_GT(tampered, 20) << relay.dump(2);
  EXPECT_EQ(count(server["rejected_unauthenticated"]) + clients.at("k1").unauthenticated,
            tampered + k3_datagrams)
      << run.output << relay.dump(2);
  // A replayed copy is rejected as replayed wherever it arrives.
  const std::int64_t replayed = count(relay["faults"][1]["duplicated"]);
  EXPECT_GT(replayed, 20) << relay.dump(2);
  EXPECT_EQ(count(server["rejected_replayed"]) + clients.at("k2").replayed, replayed)
      << run.output << relay.dump(2);
  // Nothing else refused, and k1's and k2's genuine measurements were taken.
  EXPECT_EQ(count(server["rejected_malformed"]), 0) << run.output;
  EXPECT_EQ(count(server["rejected_duplicate"]), 0) << run.output;
  EXPECT_GT(clients.at("k1").sent, 50) << run.output;
  EXPECT_GT(clients.at("k2").sent, 50) << run.output;
  EXPECT_GT(count(server["measurements_accepted"]), 100) << run.output;
  std::cout << "relay with keys: " << tampered << " tampered, " << replayed << " replayed, "
            << k3_datagrams << " from the wrong key; server rejected "
            << server["rejected_unauthenticated"] << " unauthenticated, "
            << server["rejected_replayed"] << " replayed\n";
}

}  // namespace
