// End-to-end in real time: the production server and three clients as separate processes over
// loopback UDP. This program runs alone (RUN_SERIAL), but the machine may still be loaded (other
// CI jobs), so it asserts what the rig must do at any load, not how fast this machine is: every
// measurement a client sent reaches the server and is either accepted or refused as stale (too
// late for its cycle: the machine delayed the client), nothing else is refused, and the server
// fuses exactly the cycles in which all three measurements were accepted. What load does
// change (how many are stale) is bounded only where a measurement under load showed a wide
// margin.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <utility>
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

// A json count, 0 where the path is absent (results.json leaves out zero tracking states).
std::int64_t CountAt(const nlohmann::json& object, const std::vector<std::string>& path) {
  const nlohmann::json* node = &object;
  for (const std::string& key : path) {
    if (!node->is_object() || !node->contains(key)) return 0;
    node = &(*node)[key];
  }
  return node->is_number() ? node->get<std::int64_t>() : 0;
}

// The sum of the counts under `object[method][joint]` (every reason), 0 where absent.
std::int64_t FailuresOf(const nlohmann::json& failures, const std::string& method,
                        const std::string& joint) {
  std::int64_t total = 0;
  if (!failures.contains(method) || !failures[method].contains(joint)) return 0;
  for (const auto& [reason, count] : failures[method][joint].items()) {
    total += count.get<std::int64_t>();
  }
  return total;
}

TEST(LiveTest, ServerAndClientsOverLoopback) {
  const std::string out = OutDir("live");
  // The ideal rig with small images (64 x 53 px, the Kinect's field of view): a client renders
  // its simulated Kinect inside its send slot, and k3's slot leaves it ~10 ms. At 512 x 424 a
  // Debug (coverage) build beside other jobs took longer: every k3 measurement was stale and no
  // cycle was complete. This test is of the processes and the sockets, not of the rendering.
  const std::string scenario = trigait_test::SmallImageIdealScenario();
  const int port = FreeLoopbackPort();
  ASSERT_NE(port, 0) << "no free UDP port on 127.0.0.1";
  const std::string server_address = "127.0.0.1:" + std::to_string(port);
  // The server runs 8 s from the end of its set-up, the clients 5.5 s from the end of theirs,
  // which takes longer (world and renderer: 0.2 s here, 0.5 s beside two busy loops): 2.5 s of
  // margin, so the server outlives every client's last measurement, each one sent is accounted
  // for, and every cycle accepted is fused.
  // (An ostringstream: GCC 12 warns falsely on long chains of std::string +.)
  std::ostringstream command_text;
  command_text << "(" << TRIGAIT_BINARY << " server --scenario " << scenario << " --out " << out
               << " --duration 8 --listen " << server_address << " &";
  for (const char* sensor : kSensors) {
    command_text << " " << TRIGAIT_BINARY << " client --scenario " << scenario << " --sensor "
                 << sensor << " --server " << server_address
                 << " --bind 127.0.0.1:0 --duration 5.5 &";
  }
  command_text << " wait)";
  const CommandResult run = RunShell(command_text.str());
  const std::string& output = run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("fused")) << output;
  EXPECT_EQ(results["mode"], "live");
  EXPECT_FALSE(results.contains("accuracy"));
  // A live server cannot read the clients' clocks: the sync error is not measured, and says so.
  EXPECT_EQ(results["timing"]["sync_error_ms"]["samples"].get<int>(), 0);
  EXPECT_NE(output.find("sync error: not measured"), std::string::npos) << output;

  // What each client sent (its own count, printed when it ends).
  std::map<std::string, std::int64_t> sent;
  const std::regex sent_line(R"(client (k[0-9]+): sent ([0-9]+) measurements)");
  for (auto it = std::sregex_iterator(output.begin(), output.end(), sent_line);
       it != std::sregex_iterator(); ++it) {
    sent[(*it)[1].str()] = std::stoll((*it)[2].str());
  }
  // What the server accepted: timing.csv has one row per accepted measurement.
  std::map<std::string, std::int64_t> accepted;
  std::map<std::int64_t, std::set<std::string>> accepted_by_cycle;
  for (const auto& row : ReadCsv(out + "/timing.csv")) {
    ++accepted[row.at("sensor")];
    accepted_by_cycle[std::stoll(row.at("sequence"))].insert(row.at("sensor"));
  }
  std::int64_t sent_total = 0, accepted_total = 0;
  for (const char* sensor : kSensors) {
    // Every client synchronized (it sends only then) and sent; the server took no more from it.
    EXPECT_GT(sent[sensor], 0) << sensor << "\n" << output;
    EXPECT_LE(accepted[sensor], sent[sensor]) << sensor << "\n" << output;
    sent_total += sent[sensor];
    accepted_total += accepted[sensor];
  }

  // Refusals. A malformed, unknown-sensor, duplicate or future datagram from the production
  // client is a bug at any load: none allowed. Loopback loses nothing, so every measurement a
  // client sent was accepted or refused as stale.
  const nlohmann::json& server = results["server"];
  for (const char* reason :
       {"rejected_malformed", "rejected_unknown_sensor", "rejected_duplicate", "rejected_future"}) {
    EXPECT_EQ(server[reason].get<std::int64_t>(), 0) << reason << "\n" << output;
  }
  const auto stale = server["rejected_stale"].get<std::int64_t>();
  EXPECT_EQ(accepted_total + stale, sent_total) << output;
  // A stale one arrived after its cycle was fused: the machine delayed its client past the
  // margin of its slot, which is all the time left before the fusion slot less the ~5 ms a
  // client takes to render and measure: k3 10 ms, k2 25 ms, k1 40 ms. So on a loaded machine
  // most stale ones are k3's and k2's, and no bound on them holds: in 60 runs beside two
  // CPU-bound busy loops on 2 cores (and, in some, other builds) 0-118 of 264-273 were stale,
  // k3 had 9-91 of ~91 accepted. Only k1's margin is wide: it lost at most 4 of 91 there, and
  // 23 of 75 beside four busy loops and two compilers.
  // Bound: at least half of k1's measurements accepted (stale = sent - accepted: loopback
  // loses none). A client on a wrong clock or in a wrong slot loses all of them: if it is k1
  // this bound fails, if it is k2 or k3 no cycle is complete (below).
  EXPECT_LE(2 * (sent["k1"] - accepted["k1"]), sent["k1"]) << output;

  // Fusion. A cycle is trilaterated for a joint when all three clients' measurements were
  // accepted and each had the joint tracked; with the server outliving the clients every
  // accepted cycle was fused. So per joint: fused <= the cycles with all three, and fused plus
  // the cycles the math refused >= those cycles less the ones where some sensor lost the joint
  // (at most the sum of the sensors' not_tracked counts).
  std::int64_t complete_cycles = 0;
  for (const auto& [cycle, sensors] : accepted_by_cycle) {
    complete_cycles += sensors.size() == 3 ? 1 : 0;
  }
  // At least one, or the checks below say nothing (k2 or k3 refused every time fails here).
  // Measured: 5-91 of ~91 beside two busy loops, 2-11 beside four.
  EXPECT_GE(complete_cycles, 1) << output;
  std::map<std::pair<std::string, std::string>, std::int64_t> estimate_rows;  // (method, joint)
  for (const auto& row : ReadCsv(out + "/trajectories.csv")) {
    ++estimate_rows[{row.at("method"), row.at("joint")}];
  }
  auto estimates = [&](const std::string& method, const std::string& joint) {
    const auto it = estimate_rows.find({method, joint});
    return it == estimate_rows.end() ? std::int64_t{0} : it->second;
  };
  const nlohmann::json& failures = results["fusion_failures"];
  std::int64_t estimates_total = 0;
  for (const auto& [joint, fused_json] : results["fused"].items()) {
    const auto fused = fused_json.get<std::int64_t>();
    EXPECT_EQ(estimates("trilateration", joint), fused) << joint;
    std::int64_t not_tracked = 0;
    for (const char* sensor : kSensors) {
      not_tracked += CountAt(results, {"tracking", sensor, joint, "not_tracked"});
    }
    const std::int64_t refused = FailuresOf(failures, "trilateration", joint) -
                                 CountAt(failures, {"trilateration", joint, "incomplete"});
    EXPECT_LE(fused, complete_cycles) << joint << "\n" << output;
    EXPECT_GE(fused + refused, complete_cycles - not_tracked) << joint << "\n" << output;
    estimates_total += fused;
    // Each accepted measurement of a fused cycle gives one single-sensor position per joint it
    // saw (tracked or inferred), or a counted failure.
    for (const char* sensor : kSensors) {
      const std::string method = std::string("single_") + sensor;
      const std::int64_t seen = CountAt(results, {"tracking", sensor, joint, "tracked"}) +
                                CountAt(results, {"tracking", sensor, joint, "inferred"});
      EXPECT_EQ(estimates(method, joint) + FailuresOf(failures, method, joint), seen)
          << method << " " << joint << "\n"
          << output;
      estimates_total += estimates(method, joint);
      // And one from its tracker's joint (its depth is always positive when seen here).
      const std::string tracker = std::string("tracker_") + sensor;
      EXPECT_EQ(estimates(tracker, joint) + FailuresOf(failures, tracker, joint), seen)
          << tracker << " " << joint << "\n"
          << output;
      estimates_total += estimates(tracker, joint);
    }
    // The multiview fusion: an estimate or a counted failure in every cycle the trilateration
    // had all three sensors (and in others with two views).
    const std::int64_t multiview = estimates("multiview", joint);
    EXPECT_GE(multiview + FailuresOf(failures, "multiview", joint), fused) << joint << "\n"
                                                                           << output;
    estimates_total += multiview;
    // The least squares: with three sensors, wherever the trilateration found a point.
    const std::int64_t least_squares = estimates("least_squares", joint);
    EXPECT_GE(least_squares + FailuresOf(failures, "least_squares", joint), fused) << joint << "\n"
                                                                                   << output;
    estimates_total += least_squares;
    // The tracking filter: one estimate with every multiview one.
    EXPECT_EQ(estimates("filtered", joint), multiview) << joint << "\n" << output;
    estimates_total += estimates("filtered", joint);
  }
  // Every estimate the server made is in trajectories.csv.
  EXPECT_EQ(server["estimates"].get<std::int64_t>(), estimates_total) << output;
}

}  // namespace
