// A flood at a live server (loopback only, bounded: 4 s): 100,000 datagrams a second of
// garbage, stale measurements (valid, for cycles long fused) and NTP requests, while the
// production server and three clients run as separate processes. Fusion must hold at full
// rate: the clients' measurements are accepted as without the flood, the flood is counted by
// reason, and the sync answers stay within their rate limit (no reflector). Runs alone.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rig/ntp.h"
#include "rig/wire_format.h"
#include "scenario_test_util.h"

namespace {

using trigait_test::CommandResult;
using trigait_test::FreeLoopbackPort;
using trigait_test::OutDir;
using trigait_test::ReadJson;
using trigait_test::RunShell;
using trigait_test::Scenario;

// The three kinds of flood datagram, in turn: random bytes, a stale measurement (cycle 1, long
// fused), an NTP client request.
std::vector<std::vector<std::uint8_t>> FloodDatagrams() {
  std::vector<std::vector<std::uint8_t>> datagrams;
  std::uint64_t state = 12345;
  for (int i = 0; i < 64; ++i) {
    std::vector<std::uint8_t> garbage(static_cast<std::size_t>(40 + i));
    for (auto& byte : garbage) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      byte = static_cast<std::uint8_t>(state >> 56);
    }
    datagrams.push_back(garbage);
    trigait::rig::MeasurementMessage stale;
    stale.sensor_index = static_cast<std::uint16_t>(i % 3);
    stale.cycle = 1 + i;
    datagrams.push_back(trigait::rig::Encode(stale));
    const auto ntp =
        trigait::rig::EncodeNtp(trigait::rig::NtpClientRequest(1'700'000'000'000'000'000 + i, 0));
    datagrams.emplace_back(ntp.begin(), ntp.end());
  }
  return datagrams;
}

// Sends `rate_per_s` datagrams a second to 127.0.0.1:port for `duration_s`, in batches of 64
// (sendmmsg); returns how many went out.
std::uint64_t Flood(int port, double rate_per_s, double duration_s) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return 0;
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const auto datagrams = FloodDatagrams();
  std::vector<iovec> iov(datagrams.size());
  std::vector<mmsghdr> messages(datagrams.size());
  for (std::size_t i = 0; i < datagrams.size(); ++i) {
    iov[i] = {const_cast<std::uint8_t*>(datagrams[i].data()), datagrams[i].size()};
    messages[i] = {};
    messages[i].msg_hdr.msg_name = &to;
    messages[i].msg_hdr.msg_namelen = sizeof to;
    messages[i].msg_hdr.msg_iov = &iov[i];
    messages[i].msg_hdr.msg_iovlen = 1;
  }
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t sent = 0;
  for (;;) {
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed_s >= duration_s) break;
    // Paced: never ahead of the rate.
    if (static_cast<double>(sent) > elapsed_s * rate_per_s) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    for (std::size_t at = 0; at < messages.size(); at += 64) {
      const int n =
          sendmmsg(fd, messages.data() + at,
                   static_cast<unsigned>(std::min<std::size_t>(64, messages.size() - at)), 0);
      if (n > 0) sent += static_cast<std::uint64_t>(n);
    }
  }
  close(fd);
  return sent;
}

TEST(FloodTest, FusionHoldsUnder100kDatagramsASecond) {
  const std::string out = OutDir("flood");
  const std::string scenario = trigait_test::SmallImageIdealScenario();
  const int port = FreeLoopbackPort();
  ASSERT_NE(port, 0);
  const std::string server = "127.0.0.1:" + std::to_string(port);
  std::ostringstream command;
  command << "(" << TRIGAIT_BINARY << " server --scenario " << scenario << " --out " << out
          << " --duration 9 --listen " << server << " &";
  for (const char* sensor : {"k1", "k2", "k3"}) {
    command << " " << TRIGAIT_BINARY << " client --scenario " << scenario << " --sensor " << sensor
            << " --server " << server << " --bind 127.0.0.1:0 --duration 7 &";
  }
  command << " wait)";
  // The flood from 2 s to 6 s (the clients synchronized by then), beside the processes.
  std::atomic<std::uint64_t> flooded{0};
  std::thread flooder([&] {
    std::this_thread::sleep_for(std::chrono::seconds(2));
    flooded = Flood(port, 100'000.0, 4.0);
  });
  const CommandResult run = RunShell(command.str());
  flooder.join();
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("server")) << run.output;
  const auto& s = results["server"];
  const auto count = [&](const char* key) { return s[key].get<std::int64_t>(); };
  // The flood went out at the rate, and the server took nearly all of it in (the kernel drops
  // what its buffer cannot hold; here none was dropped: 400,517 received of 400,128 flooded).
  EXPECT_GT(flooded.load(), 360'000u) << run.output;  // 90,000 a second at least
  // (What is not the clients': their measurements and sync requests are a few hundred.)
  const std::int64_t flood_seen = count("received") - count("measurements_accepted");
  std::cout << "flood: sent " << flooded.load() << ", server received " << count("received")
            << ": malformed " << count("rejected_malformed") << ", stale "
            << count("rejected_stale") << ", sync answered " << count("sync_answered")
            << ", rate-limited " << count("sync_rate_limited") << "; accepted "
            << count("measurements_accepted") << ", missing " << count("measurements_missing")
            << "\n";
  EXPECT_GT(static_cast<double>(flood_seen), 0.95 * static_cast<double>(flooded.load()))
      << run.output;
  // What each client sent was accepted, flood or not (loopback, a server that keeps up).
  std::map<std::string, std::int64_t> sent;
  const std::regex sent_line(R"(client (k[0-9]+): sent ([0-9]+) measurements)");
  std::int64_t sent_total = 0;
  for (auto it = std::sregex_iterator(run.output.begin(), run.output.end(), sent_line);
       it != std::sregex_iterator(); ++it) {
    sent_total += std::stoll((*it)[2].str());
  }
  ASSERT_GT(sent_total, 200) << run.output;
  EXPECT_GE(static_cast<double>(count("measurements_accepted")),
            0.97 * static_cast<double>(sent_total))
      << run.output;
  // The NTP requests of the flood (a third) are answered within the limit only: the burst and
  // 200 a second from that source, besides the clients' own (8 + 7 each at 1 s polls).
  EXPECT_LE(count("sync_answered"), 200 + 4 * 200 + 3 * 20) << run.output;
  EXPECT_GT(count("sync_rate_limited"), 100'000) << run.output;
  EXPECT_GT(count("rejected_malformed"), 100'000) << run.output;
}

}  // namespace
