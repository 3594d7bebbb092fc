// End-to-end in real time: the production server and three clients as separate processes over
// loopback UDP. This program runs alone (RUN_SERIAL): it measures real time.
#include <gtest/gtest.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "scenario_test_util.h"

namespace {

using trigait_test::CommandResult;
using trigait_test::OutDir;
using trigait_test::ReadJson;
using trigait_test::RunShell;
using trigait_test::Scenario;

// The server writes the fused positions it made, and refuses nothing a correct client sends.
TEST(LiveTest, ServerAndClientsOverLoopback) {
  const std::string out = OutDir("live");
  const std::string scenario = Scenario("ideal.yaml");
  const std::string server_address = "127.0.0.1:17630";
  // (An ostringstream: GCC 12 warns falsely on long chains of std::string +.)
  std::ostringstream command_text;
  command_text << "(" << TRIGAIT_BINARY << " server --scenario " << scenario << " --out " << out
               << " --duration 6 --listen " << server_address << " &";
  for (const char* sensor : {"k1", "k2", "k3"}) {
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
  // About 5 s of 60 ms cycles after the clients synchronize: at least 40 per joint.
  for (const char* joint : {"hip_left", "knee_right", "ankle_left"}) {
    ASSERT_TRUE(results["fused"].contains(joint)) << output;
    EXPECT_GE(results["fused"][joint].get<int>(), 40) << joint << "\n" << output;
  }
  EXPECT_GT(results["positions"].size(), 200u);
  EXPECT_FALSE(results.contains("accuracy"));
  // A live server cannot read the clients' clocks: the sync error is not measured, and says so.
  EXPECT_EQ(results["timing"]["sync_error_ms"]["samples"].get<int>(), 0);
  EXPECT_NE(output.find("sync error: not measured"), std::string::npos) << output;

  // Refusals. A malformed, unknown-sensor, duplicate or future datagram from the production
  // client is a bug: none allowed. A stale one (it arrived after its cycle was fused) is the
  // server doing its job when the machine delays a client by more than its slot's margin; on a
  // loaded 2-core CI machine we measured 1-5 of ~270 (with six CPU-bound runs beside the test).
  // Bound: at most 5 % of the datagrams received (measurements and sync requests).
  const nlohmann::json& server = results["server"];
  for (const char* reason :
       {"rejected_malformed", "rejected_unknown_sensor", "rejected_duplicate", "rejected_future"}) {
    EXPECT_EQ(server[reason].get<std::int64_t>(), 0) << reason << "\n" << output;
  }
  const auto received = server["received"].get<std::int64_t>();
  EXPECT_LE(server["rejected_stale"].get<std::int64_t>() * 20, received) << output;
}

}  // namespace
