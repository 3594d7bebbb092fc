#include "rig/rig_server.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <variant>

#include "tests/rig/rig_fakes.h"

namespace trigait::rig {
namespace {

using testing::ExactMessage;
using testing::ExactReading;

// What one cycle of six joints seen by three sensors gives when the messages carry no tracker
// depth: per joint the trilateration, the least squares and three singles.
constexpr std::size_t kEstimatesPerJoint = 5;
constexpr std::size_t kEstimatesPerCycle = 6 * kEstimatesPerJoint;

using core::kNsPerMs;
using core::TimeNs;

// A server on a fake world with one peer transport to inject datagrams from.
struct ServerFixture {
  testing::FakeWorld world;
  testing::FakeClock server_clock{world, 1'000 * kNsPerMs, 0.0};
  testing::FakeClock peer_clock{world};
  testing::FakeLoop loop{world, server_clock};
  testing::FakeNetwork network{world};
  testing::FakeTransport server_transport{network, {"server", 9000}, server_clock};
  testing::FakeTransport peer{network, {"peer", 1}, peer_clock};
  std::vector<core::Datagram> peer_inbox;
  RigGeometry geometry = testing::PaperLikeGeometry();
  std::unique_ptr<RigServer> server;
  // What the server handed to its callbacks (it keeps neither).
  std::vector<FusedEstimate> estimates;
  std::vector<ReceptionRecord> receptions;

  explicit ServerFixture(ScheduleConfig schedule = {}, MultiviewModel multiview = {},
                         RigGeometry rig = testing::PaperLikeGeometry(),
                         std::optional<RigKey> key = std::nullopt) {
    geometry = std::move(rig);
    ServerConfig config;
    config.listen = {"server", 9000};
    config.geometry = geometry;
    config.schedule = schedule;
    config.multiview = multiview;
    config.key = key;
    server = std::make_unique<RigServer>(config, loop, server_transport);
    server->on_estimate = [this](const FusedEstimate& e) { estimates.push_back(e); };
    server->on_reception = [this](const ReceptionRecord& r) { receptions.push_back(r); };
    peer.SetReceiveHandler([this](const core::Datagram& d) { peer_inbox.push_back(d); });
    server->Start();
  }
  void Send(const Message& message) { peer.SendTo({"server", 9000}, Encode(message)); }
  void SendBytes(const std::vector<std::uint8_t>& bytes) { peer.SendTo({"server", 9000}, bytes); }
  TimeNs ServerNow() const { return server_clock.NowNs(); }
  // Advances true time until the server clock reads `server_ns`.
  void RunUntilServer(TimeNs server_ns) { world.RunUntil(server_clock.TrueAt(server_ns)); }
};

// One cycle of every sensor's exact readings with their tracker depths (the multiview inputs),
// each message edited by `edit(sensor, joint)` before it is sent, then the fusion.
void FuseOneExactTrackerCycle(ServerFixture& f,
                              const std::function<void(int, WireJoint&)>& edit = {}) {
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  for (int i = 0; i < s.client_count(); ++i) {
    f.RunUntilServer(s.SlotStart(cycle, i));
    MeasurementMessage m = ExactMessage(f.geometry, i, cycle, s.CaptureInstant(cycle));
    for (WireJoint& w : m.joints) {
      w.tracker_depth_m = w.depth_m;
      if (edit) edit(i, w);
    }
    f.Send(m);
  }
  f.RunUntilServer(s.FusionTime(cycle) + 1);
}

// The server answers NTP (mode 3) with a mode 4 packet: the request's transmit timestamp as
// origin, arrival and departure as receive and transmit, stratum 10 and reference 127.127.1.1
// (a server of its local clock, as chrony's `local`), leap 0, the request's version and poll.
TEST(RigServerTest, AnswersNtpRequestsWithArrivalAndSendTimes) {
  ServerFixture f;
  f.world.RunFor(5 * kNsPerMs);
  const TimeNs sent_server_time = f.ServerNow();
  NtpPacket request = NtpClientRequest(424242, 3);
  request.version = 3;  // an NTPv3 client gets a version 3 answer
  f.Send(request);
  f.world.RunFor(kNsPerMs);
  ASSERT_EQ(f.peer_inbox.size(), 1u);
  ASSERT_EQ(f.peer_inbox[0].payload.size(), kNtpPacketBytes);
  const DecodeResult decoded = Decode(f.peer_inbox[0].payload);
  ASSERT_TRUE(decoded.ok());
  const auto& reply = std::get<NtpPacket>(decoded.message());
  EXPECT_EQ(reply.mode, kNtpModeServer);
  EXPECT_EQ(reply.version, 3);
  EXPECT_EQ(reply.leap, 0);
  EXPECT_EQ(reply.stratum, 10);
  EXPECT_EQ(reply.poll_log2_s, 3);
  EXPECT_EQ(reply.reference_id, kNtpLocalClockReferenceId);
  EXPECT_EQ(reply.origin_timestamp, request.transmit_timestamp);
  EXPECT_EQ(UnixNsFromNtp(reply.receive_timestamp, sent_server_time),
            sent_server_time + 100'000);                         // the fake link's 100 us
  EXPECT_EQ(reply.transmit_timestamp, reply.receive_timestamp);  // answered at once
  EXPECT_EQ(CheckNtpReply(reply), NtpReplyVerdict::kUsable);
  EXPECT_EQ(f.server->stats().sync_answered, 1u);
  EXPECT_EQ(f.server->rejected_total(), 0u);
}

TEST(RigServerTest, FusesKnownPointsByTrilaterationAndSingleSensors) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  for (int i = 0; i < 3; ++i) {
    f.RunUntilServer(s.SlotStart(cycle, i));
    f.Send(ExactMessage(f.geometry, i, cycle, s.CaptureInstant(cycle) - (i + 1) * kNsPerMs));
  }
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  const auto& estimates = f.estimates;
  // Per joint: trilateration, least squares and 3 singles (no tracker depths: no multiview).
  ASSERT_EQ(estimates.size(), 6u * kEstimatesPerJoint);
  EXPECT_EQ(f.server->stats().estimates, estimates.size());
  int trilaterations = 0;
  for (const FusedEstimate& e : estimates) {
    EXPECT_EQ(e.cycle, cycle);
    core::Vec3 truth;
    for (const auto& [joint, p] : testing::KnownJoints()) {
      if (joint == e.joint) truth = p;
    }
    EXPECT_LT((e.p_W_m - truth).Norm(), 1e-9) << e.method << " " << core::JointName(e.joint);
    if (e.method == "trilateration" || e.method == "least_squares") {
      trilaterations += e.method == "trilateration" ? 1 : 0;
      EXPECT_EQ(e.time_ns, s.CaptureInstant(cycle) - 2 * kNsPerMs);  // mean of -1, -2, -3 ms
    } else {
      ASSERT_EQ(e.method.rfind("single_k", 0), 0u) << e.method;
      const int sensor = e.method.back() - '1';
      EXPECT_EQ(e.time_ns, s.CaptureInstant(cycle) - (sensor + 1) * kNsPerMs);
    }
  }
  EXPECT_EQ(trilaterations, 6);
  const RigServer::Stats stats = f.server->stats();
  EXPECT_EQ(stats.received, 3u);
  EXPECT_EQ(stats.measurements_accepted, 3u);
  EXPECT_EQ(stats.fusion_failures, 0u);
  EXPECT_EQ(f.server->rejected_total(), 0u);
}

TEST(RigServerTest, NoTrilaterationWithoutAllThreeSensors) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  f.RunUntilServer(s.SlotStart(cycle, 0));
  f.Send(ExactMessage(f.geometry, 0, cycle, s.CaptureInstant(cycle)));
  MeasurementMessage m2 = ExactMessage(f.geometry, 1, cycle, s.CaptureInstant(cycle));
  for (WireJoint& j : m2.joints) j.state = core::TrackingState::kNotTracked;
  f.Send(m2);
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  ASSERT_EQ(f.estimates.size(), 6u);  // single_k1 only
  for (const FusedEstimate& e : f.estimates) EXPECT_EQ(e.method, "single_k1");
}

TEST(RigServerTest, SpheresThatDoNotMeetCountAFusionFailure) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  f.RunUntilServer(s.SlotStart(cycle, 0));
  for (int i = 0; i < 3; ++i) {
    MeasurementMessage m;
    m.sensor_index = static_cast<std::uint16_t>(i);
    m.cycle = cycle;
    m.capture_time_ns = s.CaptureInstant(cycle);
    WireJoint j;
    j.joint = core::JointId::kTarget;
    j.state = core::TrackingState::kInferred;
    j.depth_m = 0.5;  // 0.5 m from each of sensors 3 m apart: no common point
    m.joints = {j};
    f.Send(m);
  }
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  EXPECT_EQ(f.server->stats().fusion_failures, 2u);  // trilateration and least squares
  EXPECT_EQ(f.server->stats().trilaterations, 0u);
  EXPECT_EQ(f.estimates.size(), 3u);  // the three singles still exist
  // The reason is kept per method and joint.
  // (The messages carry no tracker depth: multiview has too few views, which is no failure
  // of the math but is counted under its reason. The least squares finds no point either: the
  // spheres' closest approach is on the sensors' plane, where the height is undetermined.)
  const auto& failures = f.server->failure_counts();
  ASSERT_EQ(failures.size(), 3u);
  EXPECT_EQ(failures.at({"trilateration", core::JointId::kTarget, "negative_radicand"}), 1u);
  EXPECT_EQ(failures.at({"least_squares", core::JointId::kTarget, "degenerate_geometry"}), 1u);
  EXPECT_EQ(failures.at({"multiview", core::JointId::kTarget, "too_few_views"}), 1u);
  // And what each sensor's tracker said.
  const auto& states = f.server->state_counts();
  ASSERT_EQ(states.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const RigServer::StateKey key{i, core::JointId::kTarget, core::TrackingState::kInferred};
    ASSERT_EQ(states.count(key), 1u) << i;
    EXPECT_EQ(states.at(key), 1u);
  }
}

TEST(RigServerTest, EveryRejectionPathIsCounted) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  f.RunUntilServer(s.SlotStart(cycle, 0));
  // Malformed: garbage, a truncated datagram, and an NTP server's answer (mode 4: never for a
  // server).
  f.SendBytes({1, 2, 3});
  auto truncated = Encode(ExactMessage(f.geometry, 0, cycle, s.CaptureInstant(cycle)));
  truncated.resize(truncated.size() - 1);
  f.SendBytes(truncated);
  f.Send(*NtpServerReply(NtpClientRequest(1, 0), 2, 3));
  // Unknown sensor.
  f.Send(ExactMessage(f.geometry, 0, cycle, s.CaptureInstant(cycle)));
  MeasurementMessage unknown = ExactMessage(f.geometry, 0, cycle, s.CaptureInstant(cycle));
  unknown.sensor_index = 3;
  f.Send(unknown);
  // Duplicate: sensor 0 and this cycle again.
  f.Send(ExactMessage(f.geometry, 0, cycle, s.CaptureInstant(cycle) + 5));
  // Too old (current - 3) and too far ahead (current + 3).
  f.Send(ExactMessage(f.geometry, 1, cycle - 3, s.CaptureInstant(cycle - 3)));
  f.Send(ExactMessage(f.geometry, 1, cycle + 3, s.CaptureInstant(cycle + 3)));
  f.world.RunFor(kNsPerMs);
  // Stale: after the cycle was fused.
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  f.Send(ExactMessage(f.geometry, 2, cycle, s.CaptureInstant(cycle)));
  f.world.RunFor(kNsPerMs);

  const RigServer::Stats stats = f.server->stats();
  EXPECT_EQ(stats.received, 9u);
  EXPECT_EQ(stats.rejected_malformed, 3u);
  EXPECT_EQ(stats.rejected_unknown_sensor, 1u);
  EXPECT_EQ(stats.rejected_duplicate, 1u);
  EXPECT_EQ(stats.rejected_stale, 2u);
  EXPECT_EQ(stats.rejected_future, 1u);
  EXPECT_EQ(f.server->rejected_total(), 8u);
  EXPECT_EQ(stats.measurements_accepted, 1u);
  EXPECT_EQ(f.receptions.size(), 1u);
  EXPECT_EQ(f.estimates.size(), 6u);  // single_k1 of the one accepted message
}

TEST(RigServerTest, ImplausibleCaptureTimesAreRejectedAndNeverOverflow) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  f.RunUntilServer(s.SlotStart(cycle, 0));
  // The extremes a hostile sender might pick, and times just outside the window (250 ms before
  // the capture instant, 20 ms after: ServerConfig's defaults).
  const core::TimeNs instant = s.CaptureInstant(cycle);
  f.Send(ExactMessage(f.geometry, 0, cycle, std::numeric_limits<core::TimeNs>::min()));
  f.Send(ExactMessage(f.geometry, 0, cycle, std::numeric_limits<core::TimeNs>::max()));
  f.Send(ExactMessage(f.geometry, 0, cycle, instant - 251 * kNsPerMs));
  f.Send(ExactMessage(f.geometry, 0, cycle, instant + 21 * kNsPerMs));
  f.world.RunFor(kNsPerMs);
  EXPECT_EQ(f.server->stats().rejected_implausible_time, 4u);
  EXPECT_EQ(f.server->stats().measurements_accepted, 0u);
  // Inside it, all three: accepted and fused (no slot taken by the rejected ones).
  f.Send(ExactMessage(f.geometry, 0, cycle, instant - 249 * kNsPerMs));
  f.Send(ExactMessage(f.geometry, 1, cycle, instant + 19 * kNsPerMs));
  f.Send(ExactMessage(f.geometry, 2, cycle, instant));
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  EXPECT_EQ(f.server->stats().measurements_accepted, 3u);
  EXPECT_EQ(f.server->stats().trilaterations, 6u);
  EXPECT_EQ(f.server->rejected_total(), 4u);
}

RigKey TestKey(std::uint8_t fill) {
  RigKey key;
  key.bytes.fill(fill);
  return key;
}

TEST(RigServerTest, WithAKeyOnlySealedDatagramsOfTheirOwnSensorCount) {
  ServerFixture f({}, {}, testing::PaperLikeGeometry(), TestKey(3));
  const DatagramAuth auth(TestKey(3));
  const DatagramAuth wrong(TestKey(4));
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  f.RunUntilServer(s.SlotStart(cycle, 0));
  const auto bytes = [&](int sensor) {
    return Encode(ExactMessage(f.geometry, sensor, cycle, s.CaptureInstant(cycle)));
  };
  // Plain, a wrong key, a forged sender (sensor 1's seal on sensor 0's message), a tampered
  // byte: all unauthenticated; none takes sensor 0's slot.
  f.SendBytes(bytes(0));
  f.SendBytes(wrong.Seal(bytes(0), 0, 1));
  f.SendBytes(auth.Seal(bytes(0), 1, 1));
  auto tampered = auth.Seal(bytes(0), 0, 2);
  tampered[20] ^= 1;
  f.SendBytes(tampered);
  f.SendBytes(auth.Seal(bytes(0), 7, 1));  // a sender the rig does not have
  f.world.RunFor(kNsPerMs);
  EXPECT_EQ(f.server->stats().rejected_unauthenticated, 5u);
  // The genuine ones: accepted; sensor 0's again with its sequence: replayed.
  const auto genuine = auth.Seal(bytes(0), 0, 10);
  f.SendBytes(genuine);
  f.SendBytes(genuine);
  f.SendBytes(auth.Seal(bytes(1), 1, 10));
  f.SendBytes(auth.Seal(bytes(2), 2, 10));
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  EXPECT_EQ(f.server->stats().rejected_replayed, 1u);
  EXPECT_EQ(f.server->stats().measurements_accepted, 3u);
  EXPECT_EQ(f.server->stats().rejected_duplicate, 0u);
  EXPECT_EQ(f.server->stats().trilaterations, 6u);
  // An NTP request: answered only sealed, by the server.
  f.SendBytes(auth.Seal(EncodeNtp(NtpClientRequest(5, 0)), 2, 11));
  f.Send(NtpClientRequest(6, 0));  // plain: no answer
  f.world.RunFor(kNsPerMs);
  ASSERT_EQ(f.peer_inbox.size(), 1u);
  const DatagramAuth::Opened answer = auth.Open(f.peer_inbox[0].payload);
  ASSERT_TRUE(answer.authentic);
  EXPECT_EQ(answer.sender, kServerSenderId);
  EXPECT_TRUE(Decode(answer.payload).ok());
  EXPECT_EQ(f.server->stats().sync_answered, 1u);
  EXPECT_EQ(f.server->stats().rejected_unauthenticated, 6u);
}

TEST(RigServerTest, WithoutAKeySyncAnswersAreRateLimitedPerSource) {
  ServerFixture f;
  // 1000 requests in 10 ms from one source: the burst of 200 answered, then about 200/s.
  for (int i = 0; i < 1000; ++i) {
    f.world.Schedule(f.world.now() + i * 10'000, [&f, i] { f.Send(NtpClientRequest(100 + i, 0)); });
  }
  f.world.RunFor(20 * kNsPerMs);
  const auto stats = f.server->stats();
  EXPECT_EQ(stats.sync_answered + stats.sync_rate_limited, 1000u);
  EXPECT_GE(stats.sync_answered, 200u);
  EXPECT_LE(stats.sync_answered, 203u);
  // A second later the bucket is full again.
  f.world.RunFor(core::kNsPerS);
  f.Send(NtpClientRequest(5000, 0));
  f.world.RunFor(kNsPerMs);
  EXPECT_EQ(f.server->stats().sync_answered, stats.sync_answered + 1);
}

TEST(RigServerTest, MissingMeasurementsAreCountedPerFusedCycle) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  f.RunUntilServer(s.SlotStart(cycle, 0));
  const std::uint64_t missing_before = f.server->stats().measurements_missing;
  const std::uint64_t fused_before = f.server->stats().cycles_fused;
  // One of three in this cycle, none in the next.
  f.Send(ExactMessage(f.geometry, 1, cycle, s.CaptureInstant(cycle)));
  f.RunUntilServer(s.FusionTime(cycle + 1) + 1);
  EXPECT_EQ(f.server->stats().cycles_fused - fused_before, 2u);
  EXPECT_EQ(f.server->stats().measurements_missing - missing_before, 2u + 3u);
}

TEST(RigServerTest, ReceptionRecordsMeasureIntervalAgainstTheDesign) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t first = s.CycleAt(f.ServerNow()) + 1;
  // Sensor k2 sends cycles first, first+1 (1 ms late), first+3 (a gap of 2 cycles, on time).
  const std::vector<std::pair<std::int64_t, TimeNs>> sends = {
      {first, 0}, {first + 1, kNsPerMs}, {first + 3, 0}};
  for (const auto& [cycle, late] : sends) {
    f.RunUntilServer(s.SlotStart(cycle, 1) + late);
    f.Send(ExactMessage(f.geometry, 1, cycle, s.CaptureInstant(cycle)));
  }
  f.world.RunFor(kNsPerMs);
  const auto& r = f.receptions;
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].sensor, "k2");
  EXPECT_FALSE(r[0].has_interval);
  EXPECT_EQ(r[0].sequence, first);
  EXPECT_TRUE(r[1].has_interval);
  EXPECT_NEAR(r[1].interval_ms, 61.0, 1e-6);
  EXPECT_NEAR(r[1].error_ms, 1.0, 1e-6);
  EXPECT_NEAR(r[2].interval_ms, 119.0, 1e-6);
  EXPECT_NEAR(r[2].error_ms, -1.0, 1e-6);
}

TEST(RigServerTest, ImpossibleGeometryThrowsNamingSensors) {
  testing::FakeWorld world;
  testing::FakeClock clock(world);
  testing::FakeLoop loop(world, clock);
  testing::FakeNetwork network(world);
  testing::FakeTransport transport(network, {"server", 1}, clock);
  ServerConfig config;
  config.geometry = testing::PaperLikeGeometry();
  config.geometry.sensors[2].p_WC_m.z = 1.01;
  try {
    RigServer server(config, loop, transport);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("k3"), std::string::npos) << e.what();
  }
  config.geometry.sensors.resize(2);
  EXPECT_THROW(RigServer(config, loop, transport), std::invalid_argument);
}

// The server clock starts at 1000 ms: the fusions of 600 ms are at 1005, 1065, ..., 1545 ms
// (cycle n at 60 n + 45 ms), ten of them.
TEST(RigServerTest, FusionKeepsRunningWithoutInputAndStopCancels) {
  ServerFixture f;
  f.world.RunFor(600 * kNsPerMs);
  EXPECT_EQ(f.server->stats().cycles_fused, 10u);
  EXPECT_TRUE(f.estimates.empty());
  f.server->Stop();
  const auto fused = f.server->stats().cycles_fused;
  f.world.RunFor(600 * kNsPerMs);
  EXPECT_EQ(f.server->stats().cycles_fused, fused);
  EXPECT_EQ(f.world.pending(), 0u);
}

// Stop, then Start again: measurements pending for a cycle not yet fused are kept, that cycle is
// fused once, and a cycle fused before the stop is never fused again.
TEST(RigServerTest, StartAfterStopKeepsPendingCyclesAndNeverFusesTwice) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  // Two sensors send, the server stops before the third and is started again within the slot.
  f.RunUntilServer(s.SlotStart(cycle, 0));
  f.Send(ExactMessage(f.geometry, 0, cycle, s.CaptureInstant(cycle)));
  f.Send(ExactMessage(f.geometry, 1, cycle, s.CaptureInstant(cycle)));
  f.world.RunFor(kNsPerMs);
  f.server->Stop();
  f.Send(ExactMessage(f.geometry, 2, cycle, s.CaptureInstant(cycle)));  // ignored: stopped
  f.world.RunFor(kNsPerMs);
  EXPECT_EQ(f.server->stats().received, 2u);
  f.server->Start();
  f.Send(ExactMessage(f.geometry, 2, cycle, s.CaptureInstant(cycle)));
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  ASSERT_EQ(f.estimates.size(), kEstimatesPerCycle);  // all three sensors' readings of the cycle
  for (const FusedEstimate& e : f.estimates) EXPECT_EQ(e.cycle, cycle);

  // Stopped and started again right after the fusion: the fused cycle is not fused again, the
  // next one is fused at its own time.
  const std::uint64_t fused_before = f.server->stats().cycles_fused;
  f.server->Stop();
  f.server->Start();
  f.RunUntilServer(s.FusionTime(cycle + 1) + 1);
  EXPECT_EQ(f.server->stats().cycles_fused, fused_before + 1);
  EXPECT_EQ(f.estimates.size(), kEstimatesPerCycle);  // nothing was sent for cycle + 1
  f.server->Start();  // a second Start is a no-op: one fusion timer, one cycle per cycle time
  f.RunUntilServer(s.FusionTime(cycle + 2) + 1);
  EXPECT_EQ(f.server->stats().cycles_fused, fused_before + 2);
}

// Stopped and started again at the very instant of a fusion, after it ran (the schedule's next
// fusion cycle at that instant is the one just fused): that cycle is not fused a second time.
TEST(RigServerTest, StartAtTheInstantOfAFusionDoesNotFuseThatCycleAgain) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  f.RunUntilServer(s.SlotStart(cycle, 0));
  for (int i = 0; i < 3; ++i) f.Send(ExactMessage(f.geometry, i, cycle, s.CaptureInstant(cycle)));
  f.RunUntilServer(s.FusionTime(cycle));  // runs the fusion timer due at exactly this time
  ASSERT_EQ(f.ServerNow(), s.FusionTime(cycle));
  ASSERT_EQ(s.NextFusionCycle(f.ServerNow()), cycle);
  ASSERT_EQ(f.estimates.size(), kEstimatesPerCycle);
  const std::uint64_t fused_before = f.server->stats().cycles_fused;
  f.server->Stop();
  f.server->Start();
  f.RunUntilServer(s.FusionTime(cycle + 1) + 1);
  EXPECT_EQ(f.server->stats().cycles_fused, fused_before + 1);  // cycle + 1 only
  EXPECT_EQ(f.estimates.size(), kEstimatesPerCycle);
  // A measurement of the fused cycle is still stale after the restart.
  f.Send(ExactMessage(f.geometry, 0, cycle, s.CaptureInstant(cycle)));
  f.world.RunFor(kNsPerMs);
  EXPECT_EQ(f.server->stats().rejected_stale, 1u);
}

// The server keeps no estimate or reception: a run far past a million estimates hands every
// one to its callbacks, and the server's state does not grow with them.
TEST(RigServerTest, KeepsNothingPerEstimateOverAMillionEstimates) {
  ServerFixture f;
  std::uint64_t estimates = 0;
  std::uint64_t receptions = 0;
  f.server->on_estimate = [&estimates](const FusedEstimate&) { ++estimates; };
  f.server->on_reception = [&receptions](const ReceptionRecord&) { ++receptions; };
  const Schedule& s = f.server->schedule();
  const std::int64_t first = s.CycleAt(f.ServerNow()) + 1;
  // 43,000 cycles (43 min at 60 ms) of three exact messages: 24 estimates each. The heap in
  // use (glibc's mallinfo2, exact for the same program and inputs) after the first 1000
  // cycles and at the end: storing the estimates would add ~100 bytes each, ~100 MB.
  constexpr std::int64_t kCycles = 43'000;
  std::size_t heap_after_warm_up = 0;
  for (std::int64_t cycle = first; cycle < first + kCycles; ++cycle) {
    if (cycle == first + 1000) heap_after_warm_up = mallinfo2().uordblks;
    f.RunUntilServer(s.SlotStart(cycle, 0));
    for (int i = 0; i < 3; ++i) {
      f.Send(ExactMessage(f.geometry, i, cycle, s.CaptureInstant(cycle)));
    }
  }
  f.RunUntilServer(s.FusionTime(first + kCycles - 1) + 1);
  const std::size_t heap_at_end = mallinfo2().uordblks;
  EXPECT_LT(heap_at_end, heap_after_warm_up + 256 * 1024)
      << "the heap grew by " << (heap_at_end - heap_after_warm_up) << " bytes";
  static_assert(kEstimatesPerCycle * kCycles > 1'000'000,
                "past the old cap of a million estimates");
  EXPECT_EQ(estimates, kEstimatesPerCycle * kCycles);
  EXPECT_EQ(receptions, 3u * kCycles);
  EXPECT_EQ(f.server->stats().estimates, estimates);
  EXPECT_EQ(f.server->stats().measurements_accepted, 3u * kCycles);
  EXPECT_EQ(f.server->rejected_total(), 0u);
}

// The paper's 45 ms schedule (no fusion slot): the fusion of cycle n is the start of cycle
// n + 1, and a measurement of cycle n that arrives in the last client's slot is fused with it.
TEST(RigServerTest, WithoutAFusionSlotFusesAtTheNextCycleStart) {
  ScheduleConfig paper;
  paper.fusion_slots = 0;
  ServerFixture f(paper);
  const Schedule& s = f.server->schedule();
  EXPECT_EQ(s.cycle_ns(), 45 * kNsPerMs);
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  EXPECT_EQ(s.FusionTime(cycle), s.CycleStart(cycle + 1));
  for (int i = 0; i < 3; ++i) {
    f.RunUntilServer(s.SlotStart(cycle, i));
    f.Send(ExactMessage(f.geometry, i, cycle, s.CaptureInstant(cycle)));
  }
  f.RunUntilServer(s.FusionTime(cycle) - 1);
  EXPECT_TRUE(f.estimates.empty());  // not before the fusion time
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  EXPECT_EQ(f.estimates.size(), kEstimatesPerCycle);
  EXPECT_EQ(f.server->rejected_total(), 0u);
}

// Any number of sensors: a rig of 5 (paper-like k1-k3 and two more, tilted and rolled), every
// sensor's exact reading and tracker joint of the six known joints. Per joint: the
// trilateration from k1-k3, least_squares, 5 singles, 5 tracker joints, multiview and filtered
// (from the first fix: the filter starts on it), each exact; the schedule has 5 client slots.
TEST(RigServerTest, FiveSensorsFuseByEveryMethod) {
  RigGeometry rig = testing::PaperLikeGeometry();
  core::SensorPlacement k4 = rig.sensors[0];
  k4.name = "k4";
  k4.p_WC_m = {-0.5, 2.5, 1.0};
  k4.yaw_deg = -10.0;
  k4.pitch_deg = -20.0;
  core::SensorPlacement k5 = k4;
  k5.name = "k5";
  k5.p_WC_m = {3.5, 2.6, 1.0};
  k5.yaw_deg = 190.0;
  k5.roll_deg = 3.0;
  rig.sensors.push_back(k4);
  rig.sensors.push_back(k5);
  ServerFixture f({}, {}, rig);
  const Schedule& s = f.server->schedule();
  EXPECT_EQ(s.client_count(), 5);
  EXPECT_EQ(s.cycle_ns(), 90 * kNsPerMs);
  FuseOneExactTrackerCycle(f);
  std::map<std::string, int> per_method;
  for (const FusedEstimate& e : f.estimates) {
    ++per_method[e.method];
    core::Vec3 truth;
    for (const auto& [joint, p] : testing::KnownJoints()) {
      if (joint == e.joint) truth = p;
    }
    EXPECT_LT((e.p_W_m - truth).Norm(), 1e-6) << e.method << " " << core::JointName(e.joint);
  }
  const std::vector<std::string> methods = {
      "filtered",   "least_squares", "multiview",  "single_k1",    "single_k2",
      "single_k3",  "single_k4",     "single_k5",  "tracker_k1",   "tracker_k2",
      "tracker_k3", "tracker_k4",    "tracker_k5", "trilateration"};
  ASSERT_EQ(per_method.size(), methods.size());
  for (const std::string& method : methods) EXPECT_EQ(per_method[method], 6) << method;
  EXPECT_EQ(f.server->stats().measurements_accepted, 5u);
  EXPECT_EQ(f.server->stats().fusion_failures, 0u);
}

// Swap repair: k2 labels the knees the wrong way round (exact tracker joints otherwise). Its
// two views make both knees inconsistent and fit exchanged, so they are exchanged: one repair
// per cycle, and every multiview knee exact with all three views. Off, nothing is exchanged
// (the consensus drops k2's wrong views instead); with nothing swapped, nothing is repaired.
TEST(RigServerTest, SwappedLegsAreRepaired) {
  const auto run = [](bool swap_repair, bool swapped) {
    MultiviewModel model;
    model.swap_repair = swap_repair;
    ServerFixture f({}, model);
    FuseOneExactTrackerCycle(f, [swapped](int sensor, WireJoint& w) {
      if (swapped && sensor == 1 && w.joint == core::JointId::kKneeLeft) {
        w.joint = core::JointId::kKneeRight;
      } else if (swapped && sensor == 1 && w.joint == core::JointId::kKneeRight) {
        w.joint = core::JointId::kKneeLeft;
      }
    });
    int exact_knees = 0;
    for (const FusedEstimate& e : f.estimates) {
      if (e.method != "multiview" ||
          (e.joint != core::JointId::kKneeLeft && e.joint != core::JointId::kKneeRight)) {
        continue;
      }
      for (const auto& [joint, p] : testing::KnownJoints()) {
        if (joint == e.joint && (e.p_W_m - p).Norm() < 1e-9) ++exact_knees;
      }
    }
    return std::make_pair(f.server->stats().swaps_repaired, exact_knees);
  };
  EXPECT_EQ(run(true, true), std::make_pair(std::uint64_t{1}, 2));
  EXPECT_EQ(run(false, true).first, 0u);
  EXPECT_EQ(run(true, false), std::make_pair(std::uint64_t{0}, 2));
}

// Border inflation: the sensor whose view of the left hip lies nearest its image's edge (the
// test finds it) reports it 50 mm too deep. With border_px between its edge distance and the
// others', only its view is inflated, by border_factor 4: the fused hip moves under a quarter
// as far as without (its weight 1/16; measured: 0.089 of the shift).
TEST(RigServerTest, ViewsAtTheImageBorderWeighLess) {
  const RigGeometry rig = testing::PaperLikeGeometry();
  const core::Vec3 hip = testing::KnownJoints()[0].second;
  std::vector<double> edge_px;
  for (const core::SensorPlacement& sensor : rig.sensors) {
    double u = 0.0, v = 0.0;
    core::ProjectToPixel(sensor.intrinsics, core::WorldToCamera(sensor, hip), u, v);
    edge_px.push_back(std::min({u + 0.5, sensor.intrinsics.width_px - 0.5 - u, v + 0.5,
                                sensor.intrinsics.height_px - 0.5 - v}));
  }
  const auto nearest =
      static_cast<int>(std::min_element(edge_px.begin(), edge_px.end()) - edge_px.begin());
  std::vector<double> sorted = edge_px;
  std::sort(sorted.begin(), sorted.end());
  ASSERT_GT(sorted[1] - sorted[0], 2.0);
  const auto shift_m = [&](double factor) {
    MultiviewModel model;
    model.border_px = 0.5 * (sorted[0] + sorted[1]);
    model.border_factor = factor;
    ServerFixture f({}, model);
    FuseOneExactTrackerCycle(f, [nearest](int sensor, WireJoint& w) {
      if (sensor == nearest && w.joint == core::JointId::kHipLeft) w.tracker_depth_m += 0.05;
    });
    for (const FusedEstimate& e : f.estimates) {
      if (e.method == "multiview" && e.joint == core::JointId::kHipLeft)
        return (e.p_W_m - hip).Norm();
    }
    return -1.0;
  };
  const double plain_m = shift_m(1.0);
  const double inflated_m = shift_m(4.0);
  ASSERT_GT(plain_m, 0.005);
  EXPECT_LT(inflated_m, 0.25 * plain_m) << inflated_m << " " << plain_m;
  EXPECT_GT(inflated_m, 0.0);
}

// Time alignment: a hip moving at a constant 1.2 m/s, seen by the three sensors in frames
// taken 0, 12 and 28 ms before the cycle start (exact tracker joints). Aligned, each view is
// moved to the views' mean time along the tracked velocity, and after 2 s of cycles (the
// filter has learnt the velocity) multiview is exact at that time to 0.1 mm; fused as taken,
// the views' unequal weights leave it millimetres off (measured: 8.1 mm; bound 4 mm).
TEST(RigServerTest, TimeAlignmentFusesTheViewsAtOneInstant) {
  const core::Vec3 start_W_m{1.0, 2.2, 0.9};
  const core::Vec3 velocity_W_m_s{1.2, 0.3, 0.0};
  const TimeNs frame_age_ns[3] = {0, 12 * kNsPerMs, 28 * kNsPerMs};
  auto final_error_m = [&](bool time_align) {
    MultiviewModel model;
    model.time_align = time_align;
    ServerFixture f({}, model);
    const Schedule& s = f.server->schedule();
    const std::int64_t first = s.CycleAt(f.ServerNow()) + 1;
    double error_m = -1.0;
    for (std::int64_t cycle = first; cycle < first + 34; ++cycle) {
      for (int i = 0; i < 3; ++i) {
        f.RunUntilServer(s.SlotStart(cycle, i));
        const TimeNs capture_ns = s.CaptureInstant(cycle) - frame_age_ns[i];
        const core::Vec3 p_W = start_W_m + core::NsToSeconds(capture_ns) * velocity_W_m_s;
        MeasurementMessage m;
        m.sensor_index = static_cast<std::uint16_t>(i);
        m.cycle = cycle;
        m.capture_time_ns = capture_ns;
        m.send_time_ns = capture_ns;
        WireJoint w = ExactReading(f.geometry.sensors[static_cast<std::size_t>(i)],
                                   core::JointId::kHipLeft, p_W);
        w.tracker_depth_m = w.depth_m;
        m.joints.push_back(w);
        f.Send(m);
      }
      f.RunUntilServer(s.FusionTime(cycle) + 1);
    }
    int multiview_estimates = 0;
    for (const FusedEstimate& e : f.estimates) {
      if (e.method != "multiview") continue;
      ++multiview_estimates;
      const core::Vec3 truth = start_W_m + core::NsToSeconds(e.time_ns) * velocity_W_m_s;
      error_m = (e.p_W_m - truth).Norm();
    }
    EXPECT_EQ(multiview_estimates, 34);
    return error_m;
  };
  EXPECT_LT(final_error_m(true), 1e-4);
  EXPECT_GT(final_error_m(false), 4e-3);
}

}  // namespace
}  // namespace trigait::rig
