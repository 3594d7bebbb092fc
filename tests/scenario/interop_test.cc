// Interop with a real NTP implementation: Debian's chrony 4.3, both directions, on loopback.
// chronyd is never installed (its service would act on the machine's clock): the test's set-up
// takes the binary out of the package (apt-get download chrony, dpkg-deb -x) into the build
// tree, and runs it with -x (no clock control), -d (foreground), -u root (the package's _chrony
// user does not exist), on a free port of 127.0.0.1 serving its local clock at stratum 8.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "scenario_test_util.h"

namespace {

using trigait_test::CommandResult;
using trigait_test::FreeLoopbackPort;
using trigait_test::OutDir;
using trigait_test::ReadCsv;
using trigait_test::ReadJson;
using trigait_test::RunShell;
using trigait_test::RunTrigait;
using trigait_test::Scenario;

// chronyd, taken out of Debian's package once per build tree.
std::string ChronydPath(std::string* problem) {
  const std::string dir = std::string(TRIGAIT_TEST_OUT) + "/chrony";
  const std::string chronyd = dir + "/root/usr/sbin/chronyd";
  if (std::filesystem::exists(chronyd)) return chronyd;
  std::filesystem::create_directories(dir);
  const CommandResult fetch =
      RunShell("cd " + dir + " && rm -f chrony_*.deb && apt-get download chrony && " +
               "dpkg-deb -x chrony_*.deb root");
  if (fetch.exit_status != 0 || !std::filesystem::exists(chronyd)) {
    *problem =
        "could not take chronyd out of Debian's chrony package (apt-get download chrony, "
        "dpkg-deb -x):\n" +
        fetch.output;
    return "";
  }
  return chronyd;
}

// A chronyd serving its local clock at stratum 8 on 127.0.0.1, for the whole suite.
class ChronyInteropTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    chronyd_ = ChronydPath(&problem_);
    if (chronyd_.empty()) return;
    const std::string dir = OutDir("chrony_server");
    std::filesystem::create_directories(dir);
    port_ = FreeLoopbackPort();
    std::ofstream(dir + "/chrony.conf") << "port " << port_ << "\n"
                                        << "bindaddress 127.0.0.1\n"
                                        << "allow 127.0.0.1\n"
                                        << "cmdport 0\n"
                                        << "local stratum 8\n"
                                        << "pidfile " << dir << "/chronyd.pid\n";
    RunShell(chronyd_ + " -x -d -u root -f " + dir + "/chrony.conf > " + dir +
             "/chronyd.log 2>&1 &");
    pid_file_ = dir + "/chronyd.pid";
    // Ready when it answers (up to 5 s).
    for (int attempt = 0; attempt < 20; ++attempt) {
      if (RunTrigait("ntp query " + address() + " --count 1 --timeout 0.25").exit_status == 0) {
        return;
      }
    }
    problem_ = "chronyd did not answer on " + address();
  }
  static void TearDownTestSuite() {
    std::ifstream pid_file(pid_file_);
    int pid = 0;
    if (pid_file >> pid && pid > 0) kill(pid, SIGTERM);
  }
  void SetUp() override {
    if (!problem_.empty()) GTEST_FAIL() << problem_;
  }
  static std::string address() { return "127.0.0.1:" + std::to_string(port_); }

  static std::string chronyd_;
  static std::string problem_;
  static std::string pid_file_;
  static int port_;
};
std::string ChronyInteropTest::chronyd_;
std::string ChronyInteropTest::problem_;
std::string ChronyInteropTest::pid_file_;
int ChronyInteropTest::port_ = 0;

nlohmann::json QueryJson(const std::string& arguments, CommandResult* run) {
  *run = RunTrigait("ntp query " + arguments + " --json");
  const auto start = run->output.find('{');
  if (start == std::string::npos) return nlohmann::json::object();
  return nlohmann::json::parse(run->output.substr(start), nullptr, false);
}

// (a) trigait's NTP client measures chronyd: stratum 8 of its local clock, offset near 0 (the
// same machine's clock on both sides), a loopback delay.
TEST_F(ChronyInteropTest, TrigaitMeasuresChronyd) {
  CommandResult run;
  const nlohmann::json result = QueryJson(address() + " --count 8 --interval 0.05", &run);
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_EQ(result["answered"], 8) << run.output;
  EXPECT_EQ(result["stratum"], 8);
  EXPECT_EQ(result["leap"], 0);
  EXPECT_EQ(result["reference_id"], "127.127.1.1");
  const double offset_ms = result["offset_ms"].get<double>();
  RecordProperty("offset_ms", std::to_string(offset_ms));
  RecordProperty("delay_ms", std::to_string(result["delay_ms"].get<double>()));
  EXPECT_LT(std::abs(offset_ms), 0.5) << run.output;
  EXPECT_LT(result["delay_ms"].get<double>(), 5.0) << run.output;
}

// (c) An offset of +0.5 s and a rate 100 ppm fast, injected into trigait's clock: chronyd's time
// is then 0.5 s behind (and falling behind by 100 us a second), and the client's estimator fits
// both: offset within 3 ms of -500 ms, drift within 20 ppm of -100 ppm (24 exchanges over 6 s).
TEST_F(ChronyInteropTest, AnInjectedOffsetAndDriftAreMeasured) {
  CommandResult run;
  const nlohmann::json result = QueryJson(
      address() + " --count 24 --interval 0.25 --clock-offset-ms 500 --clock-drift-ppm 100", &run);
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_EQ(result["answered"], 24) << run.output;
  const double offset_ms = result["offset_ms"].get<double>();
  const double drift_ppm = result["drift_ppm"].get<double>();
  RecordProperty("offset_ms", std::to_string(offset_ms));
  RecordProperty("drift_ppm", std::to_string(drift_ppm));
  EXPECT_NEAR(offset_ms, -500.0, 3.0) << run.output;
  EXPECT_TRUE(result["drift_fitted"].get<bool>()) << run.output;
  EXPECT_NEAR(drift_ppm, -100.0, 20.0) << run.output;
}

// chronyd -Q (measure once and exit) against `trigait server`: "System clock wrong by X seconds".
double ChronydMeasures(const std::string& chronyd, int port, std::string* output) {
  const CommandResult run =
      RunShell("timeout 20 " + chronyd + " -Q -u root -f /dev/null 'server 127.0.0.1 port " +
               std::to_string(port) + " iburst maxsamples 4'");
  *output = run.output;
  std::smatch match;
  static const std::regex wrong_by(R"(System clock wrong by (-?[0-9.]+) seconds)");
  if (!std::regex_search(run.output, match, wrong_by)) return NAN;
  return std::stod(match[1].str());
}

// (b) chrony's own client measures `trigait server` (it answers NTP on its rig port): offset
// near 0; with +0.5 s and 100 ppm injected into the server's clock, 0.5 s (plus 100 ppm of the
// seconds since the server started).
TEST_F(ChronyInteropTest, ChronydMeasuresTrigaitServer) {
  for (const bool injected : {false, true}) {
    const int port = FreeLoopbackPort();
    const std::string out = OutDir(injected ? "ntp_server_injected" : "ntp_server");
    const std::string extra = injected ? " --clock-offset-ms 500 --clock-drift-ppm 100" : "";
    RunShell(std::string(TRIGAIT_BINARY) + " server --scenario " + Scenario("ideal.yaml") +
             " --out " + out + " --duration 8 --listen 127.0.0.1:" + std::to_string(port) + extra +
             " > " + out + ".log 2>&1 &");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    std::string output;
    const double wrong_by_s = ChronydMeasures(chronyd_, port, &output);
    RecordProperty(injected ? "injected_offset_s" : "offset_s", std::to_string(wrong_by_s));
    ASSERT_TRUE(std::isfinite(wrong_by_s)) << output;
    if (injected) {
      EXPECT_GT(wrong_by_s, 0.4995) << output;
      EXPECT_LT(wrong_by_s, 0.5025) << output;
    } else {
      EXPECT_LT(std::abs(wrong_by_s), 0.0005) << output;
    }
  }
}

// A trigait client whose clock syncs to chronyd (--sync-server) while it sends to a trigait
// server: both keep the machine's time, so its measurements land in their slots and the
// server accepts them.
TEST_F(ChronyInteropTest, AClientSyncedToChronydFeedsTheServer) {
  const std::string out = OutDir("ntp_client");
  const int port = FreeLoopbackPort();
  const std::string server_address = "127.0.0.1:" + std::to_string(port);
  // The live test's small images (the client renders in real time).
  std::string scenario = Scenario("ideal.yaml");
  for (int k = 0; k < 3; ++k) {
    scenario += " --set 'rig.sensors[" + std::to_string(k) +
                "].intrinsics={width_px: 64, height_px: 53, fx_px: 45.68, fy_px: 45.68, "
                "cx_px: 31.86, cy_px: 25.67}'";
  }
  std::ostringstream command;
  command << "(" << TRIGAIT_BINARY << " server --scenario " << scenario << " --out " << out
          << " --duration 6 --listen " << server_address << " & " << TRIGAIT_BINARY
          << " client --scenario " << scenario << " --sensor k1 --server " << server_address
          << " --sync-server " << address() << " --bind 127.0.0.1:0 --duration 3.5 & wait)";
  const CommandResult run = RunShell(command.str());
  EXPECT_NE(run.output.find("clock synced to " + address()), std::string::npos) << run.output;
  std::smatch match;
  ASSERT_TRUE(std::regex_search(
      run.output, match, std::regex(R"(client k1: sent ([0-9]+) measurements, ([0-9]+) sync)")))
      << run.output;
  const int sent = std::stoi(match[1].str());
  const int replies = std::stoi(match[2].str());
  EXPECT_GE(replies, 8) << run.output;  // the burst and the polls, from chronyd
  EXPECT_GT(sent, 20) << run.output;    // ~50 cycles in 3 s once synchronized
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("server")) << run.output;
  EXPECT_EQ(results["server"]["sync_answered"], 0) << "the server answered no sync";
  int accepted = 0;
  for (const auto& row : ReadCsv(out + "/timing.csv")) accepted += row.at("sensor") == "k1" ? 1 : 0;
  RecordProperty("sent", sent);
  RecordProperty("accepted", accepted);
  EXPECT_GE(accepted, sent - 2) << run.output;  // loopback; at most the last ones after the end
}

// Without chrony: `trigait ntp query` against `trigait server` (stratum 10, 127.127.1.1, the
// machine's own time), and against a port where nothing answers (exit 2, saying so).
TEST(NtpQueryTest, QueriesTrigaitsServerAndNamesSilence) {
  const int port = FreeLoopbackPort();
  const std::string out = OutDir("ntp_query_server");
  RunShell(std::string(TRIGAIT_BINARY) + " server --scenario " + Scenario("ideal.yaml") +
           " --out " + out + " --duration 4 --listen 127.0.0.1:" + std::to_string(port) + " > " +
           out + ".log 2>&1 &");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  CommandResult run;
  const nlohmann::json result =
      QueryJson("127.0.0.1:" + std::to_string(port) + " --count 4 --interval 0.05", &run);
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_EQ(result["answered"], 4);
  EXPECT_EQ(result["stratum"], 10);
  EXPECT_EQ(result["reference_id"], "127.127.1.1");
  EXPECT_LT(std::abs(result["offset_ms"].get<double>()), 0.5) << run.output;
  ASSERT_EQ(result["samples"].size(), 4u);

  const CommandResult silent = RunTrigait(
      "ntp query 127.0.0.1:" + std::to_string(FreeLoopbackPort()) + " --count 2 --timeout 0.2");
  EXPECT_EQ(silent.exit_status, 2);
  EXPECT_NE(silent.output.find("no answer within 0.2 s of the last"), std::string::npos)
      << silent.output;
  const CommandResult bad = RunTrigait("ntp query localhost");
  EXPECT_EQ(bad.exit_status, 2);
  EXPECT_NE(bad.output.find("expected address:port"), std::string::npos) << bad.output;
}

}  // namespace
