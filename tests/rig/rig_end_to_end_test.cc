// End to end: three RigClients and a RigServer over the fakes, each client on its own clock
// (offset and drift), with seeded network jitter; the server must recover the known joint
// positions and keep its statistics clean.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>

#include "core/random.h"
#include "rig/rig_client.h"
#include "rig/rig_server.h"
#include "tests/rig/rig_fakes.h"

namespace trigait::rig {
namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::kNsPerUs;
using core::TimeNs;

struct RigRun {
  std::vector<FusedEstimate> estimates;
  std::vector<ReceptionRecord> receptions;
  RigServer::Stats server_stats;
  std::uint64_t server_rejected = 0;
  std::vector<RigClient::Stats> client_stats;
  std::vector<TimeNs> sync_errors_ns;  // |client SyncedNow - server now| at the end
};

RigRun RunRig(MeasurementConfig measurement, std::uint64_t seed, TimeNs duration_ns,
              int fill_px = 30, ScheduleConfig schedule = {}) {
  testing::FakeWorld world;
  testing::FakeNetwork network(world);
  // Symmetric base delay of 300 us plus seeded jitter of up to 50 us per datagram.
  core::Rng jitter = core::Rng::Derive(seed, "network");
  network.delay_ns = [&jitter](const core::Endpoint&, const core::Endpoint&) {
    return TimeNs{300'000} + static_cast<TimeNs>(jitter.Uniform(0.0, 50'000.0));
  };
  const RigGeometry geometry = testing::PaperLikeGeometry();
  testing::FakeClock server_clock(world, 1'000 * kNsPerS, 0.0);
  testing::FakeLoop server_loop(world, server_clock);
  testing::FakeTransport server_transport(network, {"server", 9000}, server_clock);
  ServerConfig server_config;
  server_config.listen = {"server", 9000};
  server_config.geometry = geometry;
  server_config.schedule = schedule;
  RigServer server(server_config, server_loop, server_transport);
  RigRun run;
  server.on_estimate = [&run](const FusedEstimate& e) { run.estimates.push_back(e); };
  server.on_reception = [&run](const ReceptionRecord& r) { run.receptions.push_back(r); };

  // Clients: offsets of seconds to minutes against the server, drifts of tens of ppm.
  const TimeNs offsets_ns[3] = {-2 * kNsPerS, 37 * kNsPerS + 123'456, 600 * kNsPerS};
  const double drifts_ppm[3] = {45.0, -70.0, 12.0};
  std::vector<std::unique_ptr<testing::FakeClock>> clocks;
  std::vector<std::unique_ptr<testing::FakeLoop>> loops;
  std::vector<std::unique_ptr<testing::FakeTransport>> transports;
  std::vector<std::unique_ptr<testing::FakeSensorDriver>> drivers;
  std::vector<std::unique_ptr<RigClient>> clients;
  for (int i = 0; i < 3; ++i) {
    const auto& sensor = geometry.sensors[static_cast<std::size_t>(i)];
    clocks.push_back(std::make_unique<testing::FakeClock>(world, 1'000 * kNsPerS + offsets_ns[i],
                                                          drifts_ppm[i]));
    loops.push_back(std::make_unique<testing::FakeLoop>(world, *clocks.back()));
    transports.push_back(std::make_unique<testing::FakeTransport>(
        network, core::Endpoint{sensor.name, 5000}, *clocks.back()));
    drivers.push_back(std::make_unique<testing::FakeSensorDriver>(sensor, *clocks.back(),
                                                                  testing::KnownJoints()));
    drivers.back()->phase_ns = (i + 1) * 9 * kNsPerMs;
    drivers.back()->fill_px = fill_px;
    ClientConfig config;
    config.sensor_name = sensor.name;
    config.sensor_index = i;
    config.server = {"server", 9000};
    config.measurement = measurement;
    config.schedule = schedule;
    clients.push_back(
        std::make_unique<RigClient>(config, *loops.back(), *transports.back(), *drivers.back()));
  }
  server.Start();
  // Clients start a little apart.
  for (int i = 0; i < 3; ++i) {
    world.Schedule(world.now() + i * 7 * kNsPerMs,
                   [&clients, i] { clients[static_cast<std::size_t>(i)]->Start(); });
  }
  world.RunFor(duration_ns);

  run.server_stats = server.stats();
  run.server_rejected = server.rejected_total();
  for (const auto& client : clients) {
    run.client_stats.push_back(client->stats());
    run.sync_errors_ns.push_back(std::abs(client->SyncedNowNs() - server_clock.NowNs()));
    client->Stop();
  }
  server.Stop();
  return run;
}

core::Vec3 Truth(core::JointId joint) {
  for (const auto& [j, p] : testing::KnownJoints()) {
    if (j == joint) return p;
  }
  return {};
}

TEST(RigEndToEndTest, ThreeClientsRecoverKnownPositionsWithTrackerDepth) {
  MeasurementConfig tracker;
  tracker.depth_source = MeasurementConfig::DepthSource::kTrackerJoint;
  const RigRun run = RunRig(tracker, 1, 10 * kNsPerS);
  // Every cycle after the sync burst (~150 ms) is fused by trilateration for all six joints:
  // 10 s / 60 ms = 166 cycles, minus at most 4 for start-up.
  std::map<std::int64_t, int> trilaterations_per_cycle;
  std::size_t singles = 0;
  for (const FusedEstimate& e : run.estimates) {
    EXPECT_LT((e.p_W_m - Truth(e.joint)).Norm(), 1e-6) << e.method << " cycle " << e.cycle;
    if (e.method == "trilateration") {
      ++trilaterations_per_cycle[e.cycle];
    } else {
      ++singles;
    }
  }
  EXPECT_GE(trilaterations_per_cycle.size(), 162u);
  for (const auto& [cycle, count] : trilaterations_per_cycle) EXPECT_EQ(count, 6) << cycle;
  EXPECT_GE(singles, 3 * 6 * trilaterations_per_cycle.size());

  // Clean statistics: no rejection, no fusion failure, no missing frame.
  EXPECT_EQ(run.server_rejected, 0u);
  EXPECT_EQ(run.server_stats.fusion_failures, 0u);
  EXPECT_EQ(run.server_stats.estimates, run.estimates.size());
  for (const RigClient::Stats& s : run.client_stats) {
    EXPECT_EQ(s.frames_missing, 0u);
    EXPECT_EQ(s.rejected, 0u);
    EXPECT_EQ(s.late_skipped, 0u);
    EXPECT_EQ(s.send_failures, 0u);
    EXPECT_EQ(s.sync_requests, s.sync_responses);
  }
  // Sync: jitter <= 50 us per direction bounds the offset error by 25 us plus the drift-fit
  // error. Measured: at most 7.6 us; bound 15 us.
  ASSERT_EQ(run.sync_errors_ns.size(), 3u);
  for (const TimeNs error : run.sync_errors_ns) EXPECT_LT(error, 15 * kNsPerUs);
  // Timing: consecutive datagrams of one sensor 60 ms apart within the jitter (the 50 us of
  // each datagram's delay plus the sync estimate's moves). Measured: at most 0.083 ms; bound
  // 0.12 ms.
  std::size_t with_interval = 0;
  for (const ReceptionRecord& r : run.receptions) {
    if (!r.has_interval) continue;
    ++with_interval;
    EXPECT_LT(std::abs(r.error_ms), 0.12) << r.sensor << " " << r.sequence;
  }
  EXPECT_GE(with_interval, 3u * 160u);
}

TEST(RigEndToEndTest, DepthPatchModeIsAccurateToTheMillimetreRounding) {
  // The fake's depth image holds each joint's depth rounded to whole mm in a flat 6 x 6 square
  // and the patch is 5 x 5 (the joints are >= 10 px apart in every view, so no patch sees a
  // neighbour; with the paper's 20 px patch the two knees overlap in k2's view). D is then off
  // by <= 0.5 mm: a single-sensor position by <= 0.5 mm / cos(theta) (bound 0.6 mm); a
  // trilateration by up to about 1 mm in x, y, but in z by (r1 / dz) times the range error, dz
  // the joint's distance below the sensor plane (the paper's ill-conditioning near the plane):
  // up to 1 mm x (1 + r1 / dz). Measured: at most 0.17 mm x (1 + r1 / dz) (these joints'
  // roundings partly cancel); bound 0.5 mm x (1 + r1 / dz).
  MeasurementConfig patch;
  patch.patch_px = 5;
  const RigRun run = RunRig(patch, 2, 3 * kNsPerS, 6);
  const RigGeometry geometry = testing::PaperLikeGeometry();
  double worst_single_m = 0.0;
  double worst_tracker_m = 0.0;
  std::size_t tracker_estimates = 0;
  std::size_t least_squares = 0;
  std::size_t filtered = 0;
  double worst_filtered_m = 0.0;
  std::size_t trilaterations = 0;
  std::size_t singles = 0;
  for (const FusedEstimate& e : run.estimates) {
    const core::Vec3 truth = Truth(e.joint);
    const double error_m = (e.p_W_m - truth).Norm();
    if (e.method.rfind("single_", 0) == 0) {
      ++singles;
      worst_single_m = std::max(worst_single_m, error_m);
      continue;
    }
    // The least squares of three ranges is the trilateration's point (checked like it).
    if (e.method == "least_squares") {
      const double r1_m = (truth - geometry.sensors[0].p_WC_m).Norm();
      const double dz_m = geometry.sensors[0].p_WC_m.z - truth.z;
      EXPECT_LT(error_m, 0.5e-3 * (1.0 + r1_m / dz_m)) << core::JointName(e.joint);
      ++least_squares;
      continue;
    }
    // The tracking filter blends the exact fixes with its prediction: close, not exact.
    if (e.method == "filtered") {
      worst_filtered_m = std::max(worst_filtered_m, error_m);
      ++filtered;
      continue;
    }
    // The tracker's joints (exact here) and their fusion.
    if (e.method.rfind("tracker_", 0) == 0 || e.method == "multiview") {
      worst_tracker_m = std::max(worst_tracker_m, error_m);
      ++tracker_estimates;
      continue;
    }
    ++trilaterations;
    const double r1_m = (truth - geometry.sensors[0].p_WC_m).Norm();
    const double dz_m = geometry.sensors[0].p_WC_m.z - truth.z;
    EXPECT_LT(error_m, 0.5e-3 * (1.0 + r1_m / dz_m)) << core::JointName(e.joint);
  }
  // 3 s / 60 ms = 50 cycles, minus at most 4 for start-up, each with six joints fused and 18
  // single-sensor positions: the bounds above were checked on every one.
  EXPECT_GE(trilaterations, 6u * 46u);
  EXPECT_EQ(singles, 3u * trilaterations);
  EXPECT_LT(worst_single_m, 0.6e-3);
  EXPECT_EQ(tracker_estimates, 4u * trilaterations);  // three sensors' and the multiview
  EXPECT_EQ(least_squares, trilaterations);
  EXPECT_EQ(filtered, trilaterations);
  EXPECT_LT(worst_filtered_m, 0.05);
  EXPECT_LT(worst_tracker_m, 1e-9);
  EXPECT_EQ(run.server_rejected, 0u);
  EXPECT_EQ(run.server_stats.fusion_failures, 0u);
}

// The paper's own schedule: three 15 ms slots and no separate fusion slot (45 ms cycles): the
// server fuses a cycle when the next starts, and nothing a client sends in time is stale.
TEST(RigEndToEndTest, NoFusionSlotFusesEveryCycleAtTheNextCycleStart) {
  MeasurementConfig tracker;
  tracker.depth_source = MeasurementConfig::DepthSource::kTrackerJoint;
  ScheduleConfig paper;
  paper.fusion_slots = 0;
  const RigRun run = RunRig(tracker, 3, 3 * kNsPerS, 30, paper);
  // 3 s / 45 ms = 66 cycles, minus at most 4 for start-up, each with all six joints.
  std::map<std::int64_t, int> trilaterations_per_cycle;
  for (const FusedEstimate& e : run.estimates) {
    EXPECT_LT((e.p_W_m - Truth(e.joint)).Norm(), 1e-6) << e.method << " cycle " << e.cycle;
    if (e.method == "trilateration") ++trilaterations_per_cycle[e.cycle];
  }
  EXPECT_GE(trilaterations_per_cycle.size(), 62u);
  for (const auto& [cycle, count] : trilaterations_per_cycle) EXPECT_EQ(count, 6) << cycle;
  EXPECT_EQ(run.server_rejected, 0u);
  // Each sensor's datagrams arrive 45 ms apart (within the jitter; measured: at most
  // 0.063 ms, bound 0.12 ms).
  std::size_t with_interval = 0;
  for (const ReceptionRecord& r : run.receptions) {
    if (!r.has_interval) continue;
    ++with_interval;
    EXPECT_NEAR(r.interval_ms, 45.0, 0.12) << r.sensor << " " << r.sequence;
  }
  EXPECT_GE(with_interval, 3u * 60u);
  for (const RigClient::Stats& s : run.client_stats) EXPECT_EQ(s.late_skipped, 0u);
}

TEST(RigEndToEndTest, DeterministicBySeed) {
  const RigRun a = RunRig(MeasurementConfig{}, 5, 2 * kNsPerS);
  const RigRun b = RunRig(MeasurementConfig{}, 5, 2 * kNsPerS);
  const RigRun c = RunRig(MeasurementConfig{}, 6, 2 * kNsPerS);
  auto trace = [](const RigRun& run) {
    std::uint64_t hash = core::Fnv1a64("");
    for (const ReceptionRecord& r : run.receptions) {
      hash = core::Fnv1a64(r.sensor + std::to_string(r.receive_time_ns), hash);
    }
    for (const FusedEstimate& e : run.estimates) {
      hash = core::Fnv1a64(e.method + std::to_string(e.time_ns) + std::to_string(e.p_W_m.x), hash);
    }
    return hash;
  };
  // The trace covers the run: receptions (their times carry the seeded jitter) and estimates.
  ASSERT_GE(a.receptions.size(), 3u * 25u);
  ASSERT_GE(a.estimates.size(), 24u * 25u);
  EXPECT_EQ(trace(a), trace(b));
  EXPECT_NE(trace(a), trace(c));
}

}  // namespace
}  // namespace trigait::rig
