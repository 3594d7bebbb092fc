#include "rig/rig_server.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <variant>

#include "tests/rig/rig_fakes.h"

namespace trigait::rig {
namespace {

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

  ServerFixture() {
    ServerConfig config;
    config.listen = {"server", 9000};
    config.geometry = geometry;
    server = std::make_unique<RigServer>(config, loop, server_transport);
    peer.SetReceiveHandler([this](const core::Datagram& d) { peer_inbox.push_back(d); });
    server->Start();
  }
  void Send(const Message& message) { peer.SendTo({"server", 9000}, Encode(message)); }
  void SendBytes(const std::vector<std::uint8_t>& bytes) { peer.SendTo({"server", 9000}, bytes); }
  TimeNs ServerNow() const { return server_clock.NowNs(); }
  // Advances true time until the server clock reads `server_ns`.
  void RunUntilServer(TimeNs server_ns) { world.RunUntil(server_clock.TrueAt(server_ns)); }
};

// The exact reading a sensor has of a known world point (the ideal measurement).
WireJoint ExactReading(const SensorPlacement& sensor, core::JointId joint, const core::Vec3& p_W) {
  const core::Vec3 p_C = WorldToCamera(sensor, p_W);
  WireJoint w;
  w.joint = joint;
  w.state = core::TrackingState::kTracked;
  w.depth_m = p_C.z;
  w.theta1_rad = std::atan(p_C.x / p_C.z);
  w.theta2_rad = std::atan(-p_C.y / p_C.z);
  return w;
}

MeasurementMessage ExactMessage(const RigGeometry& g, int sensor, std::int64_t cycle,
                                TimeNs capture_ns) {
  MeasurementMessage m;
  m.sensor_index = static_cast<std::uint16_t>(sensor);
  m.cycle = cycle;
  m.capture_time_ns = capture_ns;
  m.send_time_ns = capture_ns;
  for (const auto& [joint, p_W] : testing::KnownJoints()) {
    m.joints.push_back(ExactReading(g.sensors[static_cast<std::size_t>(sensor)], joint, p_W));
  }
  return m;
}

TEST(RigServerTest, AnswersSyncRequestsWithArrivalAndSendTimes) {
  ServerFixture f;
  f.world.RunFor(5 * kNsPerMs);
  const TimeNs sent_server_time = f.ServerNow();
  f.Send(SyncRequest{424242});
  f.world.RunFor(kNsPerMs);
  ASSERT_EQ(f.peer_inbox.size(), 1u);
  const DecodeResult decoded = Decode(f.peer_inbox[0].payload);
  ASSERT_TRUE(decoded.ok());
  const auto& response = std::get<SyncResponse>(decoded.message());
  EXPECT_EQ(response.t1_ns, 424242);
  EXPECT_EQ(response.t2_ns, sent_server_time + 100'000);  // the fake link's 100 us
  EXPECT_EQ(response.t3_ns, response.t2_ns);              // answered at once
  EXPECT_EQ(f.server->stats().sync_answered, 1u);
  EXPECT_EQ(f.server->rejected_total(), 0u);
}

TEST(RigServerTest, FusesKnownPointsByTrilaterationAndSingleSensors) {
  ServerFixture f;
  const Schedule& s = f.server->schedule();
  const std::int64_t cycle = s.CycleAt(f.ServerNow()) + 1;
  std::vector<FusedEstimate> observed;
  f.server->on_estimate = [&](const FusedEstimate& e) { observed.push_back(e); };
  for (int i = 0; i < 3; ++i) {
    f.RunUntilServer(s.SlotStart(cycle, i));
    f.Send(ExactMessage(f.geometry, i, cycle, s.CaptureInstant(cycle) - (i + 1) * kNsPerMs));
  }
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  const auto& estimates = f.server->estimates();
  ASSERT_EQ(estimates.size(), 6u * 4u);  // per joint: trilateration + 3 singles
  EXPECT_EQ(observed.size(), estimates.size());
  int trilaterations = 0;
  for (const FusedEstimate& e : estimates) {
    EXPECT_EQ(e.cycle, cycle);
    core::Vec3 truth;
    for (const auto& [joint, p] : testing::KnownJoints()) {
      if (joint == e.joint) truth = p;
    }
    EXPECT_LT((e.p_W_m - truth).Norm(), 1e-9) << e.method << " " << core::JointName(e.joint);
    if (e.method == "trilateration") {
      ++trilaterations;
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
  ASSERT_EQ(f.server->estimates().size(), 6u);  // single_k1 only
  for (const FusedEstimate& e : f.server->estimates()) EXPECT_EQ(e.method, "single_k1");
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
    WireJoint j;
    j.joint = core::JointId::kTarget;
    j.state = core::TrackingState::kInferred;
    j.depth_m = 0.5;  // 0.5 m from each of sensors 3 m apart: no common point
    m.joints = {j};
    f.Send(m);
  }
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  EXPECT_EQ(f.server->stats().fusion_failures, 1u);
  EXPECT_EQ(f.server->stats().trilaterations, 0u);
  EXPECT_EQ(f.server->estimates().size(), 3u);  // the three singles still exist
  // The reason is kept per method and joint.
  const auto& failures = f.server->failure_counts();
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures.begin()->first,
            (RigServer::FailureKey{"trilateration", core::JointId::kTarget, "negative_radicand"}));
  EXPECT_EQ(failures.begin()->second, 1u);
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
  // Malformed: garbage, a truncated datagram, and a SyncResponse (never sent to a server).
  f.SendBytes({1, 2, 3});
  auto truncated = Encode(ExactMessage(f.geometry, 0, cycle, 0));
  truncated.resize(truncated.size() - 1);
  f.SendBytes(truncated);
  f.Send(SyncResponse{1, 2, 3});
  // Unknown sensor.
  f.Send(ExactMessage(f.geometry, 0, cycle, 0));
  MeasurementMessage unknown = ExactMessage(f.geometry, 0, cycle, 0);
  unknown.sensor_index = 3;
  f.Send(unknown);
  // Duplicate: sensor 0 and this cycle again.
  f.Send(ExactMessage(f.geometry, 0, cycle, 5));
  // Too old (current - 3) and too far ahead (current + 3).
  f.Send(ExactMessage(f.geometry, 1, cycle - 3, 0));
  f.Send(ExactMessage(f.geometry, 1, cycle + 3, 0));
  f.world.RunFor(kNsPerMs);
  // Stale: after the cycle was fused.
  f.RunUntilServer(s.FusionTime(cycle) + 1);
  f.Send(ExactMessage(f.geometry, 2, cycle, 0));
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
  EXPECT_EQ(f.server->receptions().size(), 1u);
  EXPECT_EQ(f.server->estimates().size(), 6u);  // single_k1 of the one accepted message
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
  const auto& r = f.server->receptions();
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].sensor, "k2");
  EXPECT_FALSE(r[0].has_interval);
  EXPECT_EQ(r[0].sequence, static_cast<std::uint64_t>(first));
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

TEST(RigServerTest, FusionKeepsRunningWithoutInputAndStopCancels) {
  ServerFixture f;
  f.world.RunFor(600 * kNsPerMs);
  EXPECT_GE(f.server->stats().cycles_fused, 9u);
  EXPECT_LE(f.server->stats().cycles_fused, 11u);
  EXPECT_TRUE(f.server->estimates().empty());
  f.server->Stop();
  const auto fused = f.server->stats().cycles_fused;
  f.world.RunFor(600 * kNsPerMs);
  EXPECT_EQ(f.server->stats().cycles_fused, fused);
  EXPECT_EQ(f.world.pending(), 0u);
}

}  // namespace
}  // namespace trigait::rig
