// libFuzzer target: a real rig::RigServer (rig/rig_server.h) on a simulated netsim host, fed
// datagrams from another netsim host across a few fusion cycles (the protocol: NTP answers,
// decoding, validation, the timing records and every fusion method on what it accepts).
// The input is a list of records, each
//   control  u8   bit 0: set the wire CRC-32 (tests/fuzz/wire_checksum.h), so mutations get past
//                        the checksum to the server's validation and the fusion;
//                 bit 1: the cycle field (offset 12 of a "TGRT" datagram) is read as a signed
//                        offset in its low byte from the server's current cycle and rewritten
//                        (before the CRC), so measurements land in cycles the server still takes;
//                 bits 2-7: wait this many ms of simulated time before sending
//   length   u16  little-endian: the payload's length (cut to what is left of the input)
//   payload  length bytes, sent as one datagram.
// Checks, after running on to three cycles past the last datagram:
//   - stats().received equals the datagrams sent (a lossless, constant-delay link: all arrive);
//   - every received datagram is counted exactly once: measurements_accepted + rejected_total()
//     (malformed, unknown sensor, duplicate, stale, future, implausible time) + sync_answered +
//     sync_rate_limited + send_failures ==
//     received, with send_failures 0 (an answer to a netsim host that exists cannot fail);
//   - the sender got exactly sync_answered answers, each a mode 4 NTP packet, and the network
//     delivered nothing but the datagrams and the answers;
//   - the fusion timer kept going whatever came in: every cycle whose fusion time has passed was
//     fused once (cycles_fused), and the estimates handed on are the ones counted.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <variant>
#include <vector>

#include "core/time.h"
#include "netsim/network.h"
#include "netsim/simulator.h"
#include "rig/ntp.h"
#include "rig/rig_server.h"
#include "rig/wire_format.h"
#include "tests/fuzz/wire_checksum.h"
#include "tests/rig/rig_fakes.h"

namespace {

using trigait::core::kNsPerMs;
using trigait::core::TimeNs;

// The most datagrams one input sends, and the longest wait before one: about 3 s of simulated
// time (50 cycles of 60 ms) at most, a few ms of real time.
constexpr std::size_t kMaxDatagrams = 48;
constexpr std::uint8_t kSetChecksum = 0x01;
constexpr std::uint8_t kRelativeCycle = 0x02;
// Where a Measurement datagram's cycle (i64) is: after the header and the sensor index (u16).
constexpr std::size_t kCycleOffset = trigait::rig::kWireHeaderBytes + 2;
constexpr std::uint16_t kServerPort = 7600;
constexpr std::uint16_t kSenderPort = 5000;

// Stops the run with a message libFuzzer's crash report shows.
[[noreturn]] void Fail(const char* what, unsigned long long left, unsigned long long right) {
  std::fprintf(stderr, "server_datagram_fuzz: %s (%llu vs %llu)\n", what, left, right);
  std::abort();
}
void ExpectEqual(const char* what, std::uint64_t left, std::uint64_t right) {
  if (left != right) Fail(what, left, right);
}

// One record of the input.
struct Record {
  std::uint8_t control = 0;
  std::vector<std::uint8_t> payload;
};

// The records of `input` (at most kMaxDatagrams; a record cut short by the input's end keeps
// what there is of its payload).
std::vector<Record> SplitRecords(std::span<const std::uint8_t> input) {
  std::vector<Record> records;
  std::size_t at = 0;
  while (at + 3 <= input.size() && records.size() < kMaxDatagrams) {
    Record record;
    record.control = input[at];
    const std::size_t length = input[at + 1] | (std::size_t{input[at + 2]} << 8);
    at += 3;
    const std::size_t taken = std::min(length, input.size() - at);
    record.payload.assign(input.begin() + static_cast<std::ptrdiff_t>(at),
                          input.begin() + static_cast<std::ptrdiff_t>(at + taken));
    at += taken;
    records.push_back(std::move(record));
  }
  return records;
}

// Rewrites a "TGRT" datagram's cycle as the server's current cycle plus the signed offset in the
// field's low byte.
void MakeCycleRelative(std::vector<std::uint8_t>& payload, std::int64_t current_cycle) {
  if (payload.size() < kCycleOffset + 8 ||
      trigait::fuzz::LittleEndianU32(payload, 0) != trigait::rig::kWireMagic) {
    return;
  }
  const auto offset = static_cast<std::int8_t>(payload[kCycleOffset]);
  const auto cycle = static_cast<std::uint64_t>(current_cycle + offset);
  for (std::size_t i = 0; i < 8; ++i) {
    payload[kCycleOffset + i] = static_cast<std::uint8_t>(cycle >> (8 * i));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace netsim = trigait::netsim;
  namespace rig = trigait::rig;

  // Two hosts on a lossless link of constant delay (every datagram arrives, in order).
  netsim::Simulator simulator;
  netsim::Network network(simulator, /*seed=*/1);
  network.SetDefaultLink(netsim::LinkConfig{.delay_ms_mean = 0.2, .delay_ms_jitter = 0.0});
  netsim::Host& server_host = network.AddHost("server", netsim::ClockConfig{});
  netsim::Host& sender_host = network.AddHost("sender", netsim::ClockConfig{});

  // The server: the rig of the rig tests (three sensors), the default schedule (60 ms cycles).
  rig::ServerConfig config;
  config.listen = {"server", kServerPort};
  config.geometry = rig::testing::PaperLikeGeometry();
  rig::RigServer server(config, server_host.loop(), server_host.OpenTransport(kServerPort));
  std::uint64_t estimates_seen = 0;
  server.on_estimate = [&](const rig::FusedEstimate&) { ++estimates_seen; };
  server.Start();

  // The sender keeps the server's answers.
  trigait::core::Transport& sender = sender_host.OpenTransport(kSenderPort);
  std::vector<std::vector<std::uint8_t>> answers;
  sender.SetReceiveHandler(
      [&](const trigait::core::Datagram& datagram) { answers.push_back(datagram.payload); });

  // The datagrams, each after its wait.
  std::uint64_t sent = 0;
  for (Record& record : SplitRecords(std::span(data, size))) {
    simulator.RunFor((record.control >> 2) * kNsPerMs);
    if ((record.control & kRelativeCycle) != 0) {
      MakeCycleRelative(record.payload, server.schedule().CycleAt(server_host.clock().NowNs()));
    }
    if ((record.control & kSetChecksum) != 0) trigait::fuzz::SetWireChecksum(record.payload);
    if (sender.SendTo({"server", kServerPort}, record.payload)) ++sent;
  }
  // Three more cycles: every datagram arrives and the cycles it went to are fused.
  simulator.RunFor(3 * server.schedule().cycle_ns() + kNsPerMs / 2);

  // Every datagram arrived and is counted exactly once.
  const rig::RigServer::Stats stats = server.stats();
  ExpectEqual("stats().received != datagrams sent", stats.received, sent);
  ExpectEqual("accepted + rejected + sync answered + send failures != received",
              stats.measurements_accepted + server.rejected_total() + stats.sync_answered +
                  stats.sync_rate_limited + stats.send_failures,
              stats.received);
  ExpectEqual("an answer to an existing host failed", stats.send_failures, 0);

  // One NTP answer (mode 4) per sync request answered, and nothing else on the network.
  ExpectEqual("network delivered != datagrams sent + answers", network.stats().delivered,
              sent + stats.sync_answered);
  ExpectEqual("answers received != sync_answered", answers.size(), stats.sync_answered);
  for (const std::vector<std::uint8_t>& answer : answers) {
    const rig::DecodeResult decoded = rig::Decode(answer);
    if (!decoded.ok() || !std::holds_alternative<rig::NtpPacket>(decoded.message()) ||
        std::get<rig::NtpPacket>(decoded.message()).mode != rig::kNtpModeServer) {
      Fail("an answer is not a mode 4 NTP packet", answer.size(), 0);
    }
  }

  // The fusion timer: the server started at server time 0, so it fused cycles 0, 1, ... up to
  // the last whose fusion time has passed (timers on this clock are never late).
  const TimeNs now = server_host.clock().NowNs();
  const std::int64_t cycles_due = server.schedule().NextFusionCycle(now + 1);
  ExpectEqual("cycles fused != cycles whose fusion time passed", stats.cycles_fused,
              static_cast<std::uint64_t>(cycles_due));
  ExpectEqual("estimates handed on != estimates counted", estimates_seen, stats.estimates);

  // What the input did, for whoever crafts seeds (TRIGAIT_FUZZ_VERBOSE=1).
  static const bool verbose = std::getenv("TRIGAIT_FUZZ_VERBOSE") != nullptr;
  if (verbose) {
    std::fprintf(stderr,
                 "sent %llu: accepted %llu, rejected %llu (malformed %llu, unknown sensor %llu, "
                 "duplicate %llu, stale %llu, future %llu), sync answered %llu; cycles fused "
                 "%llu, estimates %llu, fusion failures %llu\n",
                 static_cast<unsigned long long>(sent),
                 static_cast<unsigned long long>(stats.measurements_accepted),
                 static_cast<unsigned long long>(server.rejected_total()),
                 static_cast<unsigned long long>(stats.rejected_malformed),
                 static_cast<unsigned long long>(stats.rejected_unknown_sensor),
                 static_cast<unsigned long long>(stats.rejected_duplicate),
                 static_cast<unsigned long long>(stats.rejected_stale),
                 static_cast<unsigned long long>(stats.rejected_future),
                 static_cast<unsigned long long>(stats.sync_answered),
                 static_cast<unsigned long long>(stats.cycles_fused),
                 static_cast<unsigned long long>(stats.estimates),
                 static_cast<unsigned long long>(stats.fusion_failures));
  }
  server.Stop();
  return 0;
}
