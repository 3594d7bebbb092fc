#include "rig/rig_client.h"

#include <gtest/gtest.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <variant>

#include "rig/rig_server.h"
#include "tests/rig/rig_fakes.h"

namespace trigait::rig {
namespace {

using core::kNsPerMs;
using core::kNsPerUs;
using core::TimeNs;

// One client (k2, index 1) and a real RigServer over the fakes. The client clock is 3.7 s
// behind the server's and 60 ppm fast.
struct ClientFixture {
  testing::FakeWorld world;
  testing::FakeClock server_clock{world, 50'000 * kNsPerMs, 0.0};
  testing::FakeClock client_clock{world, 50'000 * kNsPerMs - 3'700 * kNsPerMs, 60.0};
  testing::FakeLoop server_loop{world, server_clock};
  testing::FakeLoop client_loop{world, client_clock};
  testing::FakeNetwork network{world};
  testing::FakeTransport server_transport{network, {"server", 9000}, server_clock};
  testing::FakeTransport client_transport{network, {"k2", 5000}, client_clock};
  RigGeometry geometry = testing::PaperLikeGeometry();
  testing::FakeSensorDriver driver{geometry.sensors[1], client_clock, testing::KnownJoints()};
  std::unique_ptr<RigServer> server;
  std::unique_ptr<RigClient> client;
  // Measurements as they arrive at the server: (message, server receive time).
  std::vector<std::pair<MeasurementMessage, TimeNs>> arrivals;
  std::optional<DatagramAuth> auth;  // to read sealed ones

  explicit ClientFixture(ClientConfig config = {}) {
    ServerConfig server_config;
    server_config.geometry = geometry;
    server_config.key = config.key;
    server = std::make_unique<RigServer>(server_config, server_loop, server_transport);
    config.sensor_name = "k2";
    config.sensor_index = 1;
    config.server = {"server", 9000};
    client = std::make_unique<RigClient>(config, client_loop, client_transport, driver);
    if (config.key) auth.emplace(*config.key);
    network.tamper = [this](const core::Endpoint&, const core::Endpoint& to,
                            std::vector<std::uint8_t>& bytes) {
      if (to.host == "server") {
        // (With a key: the payload inside the seal.)
        std::vector<std::uint8_t> payload = bytes;
        if (auth) {
          const DatagramAuth::Opened opened = auth->Open(bytes);
          if (opened.authentic) payload.assign(opened.payload.begin(), opened.payload.end());
        }
        const DecodeResult d = Decode(payload);
        if (d.ok() && std::holds_alternative<MeasurementMessage>(d.message())) {
          arrivals.emplace_back(std::get<MeasurementMessage>(d.message()),
                                server_clock.NowNs() + 100 * kNsPerUs);
        }
      }
      return true;
    };
    server->Start();
    client->Start();
  }
};

TEST(RigClientTest, BurstSynchronizesThenSendsInItsSlot) {
  ClientFixture f;
  // The burst: 8 requests 20 ms apart; symmetric 100 us links give exact offsets, but the
  // drift (60 ppm) is not fitted over a 140 ms span: the mean offset is 70 ms old, 4.2 us off.
  f.world.RunFor(141 * kNsPerMs + 200 * kNsPerUs);
  EXPECT_EQ(f.client->stats().sync_requests, 8u);
  EXPECT_EQ(f.client->stats().sync_responses, 8u);
  ASSERT_TRUE(f.client->synchronized());
  EXPECT_LE(std::abs(f.client->SyncedNowNs() - f.server_clock.NowNs()), 5 * kNsPerUs);
  // Run 3 s: one measurement per 60 ms cycle, each sent at the start of slot 1 (15 ms in).
  f.world.RunFor(3'000 * kNsPerMs);
  const Schedule& s = f.client->schedule();
  ASSERT_GE(f.arrivals.size(), 48u);
  for (std::size_t i = 0; i < f.arrivals.size(); ++i) {
    const auto& [m, arrival] = f.arrivals[i];
    EXPECT_EQ(m.sensor_index, 1);
    if (i > 0) {
      EXPECT_EQ(m.cycle, f.arrivals[i - 1].first.cycle + 1);
    }
    // Sent at its slot start on the client's synchronized clock, and truly (on the server's
    // clock) within the sync error: in these 3 s the drift is not yet used (its fit's standard
    // error is above 10 ppm until about 4 polls), so the error grows at 60 ppm from the newest
    // sample, at most 1.06 s old (bound 80 us).
    EXPECT_LE(std::abs(m.send_time_ns - s.SlotStart(m.cycle, 1)), 1);
    const TimeNs bound = 80 * kNsPerUs;
    EXPECT_LE(std::abs(arrival - 100 * kNsPerUs - s.SlotStart(m.cycle, 1)), bound) << i;
    // The frame is the newest one by the capture instant (30 Hz: at most 33.4 ms old).
    EXPECT_LE(m.capture_time_ns, s.CaptureInstant(m.cycle) + 20 * kNsPerUs);
    EXPECT_GE(m.capture_time_ns, s.CaptureInstant(m.cycle) - 33'400 * kNsPerUs);
    EXPECT_EQ(m.joints.size(), 6u);
  }
  const RigClient::Stats stats = f.client->stats();
  EXPECT_EQ(stats.sent, f.arrivals.size());
  EXPECT_EQ(stats.frames_missing, 0u);
  EXPECT_EQ(stats.rejected, 0u);
  EXPECT_EQ(stats.sync_requests, 8u + 3u);  // + one poll per second
  EXPECT_EQ(f.server->stats().measurements_accepted, f.arrivals.size());
  EXPECT_EQ(f.server->rejected_total(), 0u);
}

TEST(RigClientTest, AClientWhoseClockWasSetSendsNothingUntilItIsInSyncAgain) {
  ClientFixture f;
  f.world.RunFor(2'000 * kNsPerMs);
  ASSERT_TRUE(f.client->synchronized());
  const std::size_t before = f.arrivals.size();
  ASSERT_GT(before, 20u);
  // Set 500 ms ahead, then 1 s more of running.
  f.client_clock.Step(500 * kNsPerMs);
  f.world.RunFor(1'000 * kNsPerMs);
  const RigClient::Stats stats = f.client->stats();
  EXPECT_EQ(stats.clock_steps, 1u);
  EXPECT_GE(stats.sends_withheld, 1u);
  EXPECT_TRUE(f.client->synchronized());
  // It sent again (the burst took ~140 ms of the second), and never a measurement stamped
  // out of sync: each one's send stamp within 100 us of the server's clock at its sending.
  ASSERT_GT(f.arrivals.size(), before + 10);
  for (const auto& [m, arrival] : f.arrivals) {
    EXPECT_LE(std::abs(arrival - 100 * kNsPerUs - m.send_time_ns), 100 * kNsPerUs) << m.cycle;
  }
  // The server took every one (no cycle twice, no stale, nothing implausible).
  EXPECT_EQ(f.server->stats().measurements_accepted, f.arrivals.size());
  EXPECT_EQ(f.server->rejected_total(), 0u);
}

TEST(RigClientTest, WithTheRigsKeyItsDatagramsAreSealedAndTaken) {
  ClientConfig config;
  RigKey key;
  key.bytes.fill(9);
  config.key = key;
  ClientFixture f(config);
  f.world.RunFor(2'000 * kNsPerMs);
  ASSERT_TRUE(f.client->synchronized());
  ASSERT_GT(f.arrivals.size(), 20u);
  EXPECT_EQ(f.server->stats().measurements_accepted, f.arrivals.size());
  EXPECT_EQ(f.server->rejected_total(), 0u);
  EXPECT_EQ(f.client->stats().rejected_unauthenticated, 0u);
  // A plain datagram to the client is not the server's: rejected unauthenticated.
  f.server_transport.SendTo({"k2", 5000}, EncodeNtp(NtpClientRequest(1, 0)));
  f.world.RunFor(kNsPerMs);
  EXPECT_EQ(f.client->stats().rejected_unauthenticated, 1u);
}

TEST(RigClientTest, NothingIsSentBeforeSynchronization) {
  ClientConfig config;
  config.sync.min_samples = 6;
  ClientFixture f(config);
  f.world.RunFor(100 * kNsPerMs);  // 5 responses so far
  EXPECT_FALSE(f.client->synchronized());
  EXPECT_TRUE(f.arrivals.empty());
  EXPECT_EQ(f.driver.calls, 0u);
}

// The client synchronizes at the 4th answer (true 60.2 ms, server clock 50,060.2 ms), so its
// first slot is cycle 835's at true 115 ms and then every 60 ms: 15 slots up to 1 s, each with
// no frame; with frames again, the 4 slots of the next 200 ms (1015 ... 1195 ms) each send.
TEST(RigClientTest, MissingFramesAreCountedNotSent) {
  ClientFixture f;
  f.driver.available = false;
  f.world.RunFor(1'000 * kNsPerMs);
  EXPECT_EQ(f.client->stats().frames_missing, 15u);
  EXPECT_EQ(f.client->stats().sent, 0u);
  EXPECT_TRUE(f.arrivals.empty());
  f.driver.available = true;
  f.world.RunFor(200 * kNsPerMs);
  EXPECT_EQ(f.client->stats().sent, 4u);
  EXPECT_EQ(f.client->stats().frames_missing, 15u);
}

TEST(RigClientTest, StrayDatagramsAreRejected) {
  ClientFixture f;
  f.world.RunFor(200 * kNsPerMs);
  testing::FakeTransport stranger(f.network, {"stranger", 1}, f.server_clock);
  stranger.SendTo({"k2", 5000}, std::vector<std::uint8_t>{0, 1, 2});
  // An answer to no request of the client's, and a request (clients answer nothing).
  stranger.SendTo({"k2", 5000}, Encode(*NtpServerReply(NtpClientRequest(123, 0), 5, 6)));
  stranger.SendTo({"k2", 5000}, Encode(NtpClientRequest(1, 0)));
  f.world.RunFor(kNsPerMs);
  EXPECT_EQ(f.client->stats().rejected, 3u);
  EXPECT_TRUE(f.client->synchronized());
}

// Slots at true 115 + 60 k ms (as in MissingFramesAreCountedNotSent). The timer of the slot at
// 235 ms was armed on time before the lateness; every later one fires 40 ms late, past the
// cycle's fusion (slot 1 at 15 ms + 40 ms > 45 ms): the 8 slots 295 ... 715 ms that fire by
// 800 ms are skipped and nothing more is sent.
TEST(RigClientTest, LateTimersSkipSlotsPastTheFusion) {
  ClientFixture f;
  f.world.RunFor(200 * kNsPerMs);
  ASSERT_EQ(f.client->stats().sent, 2u);
  f.client_loop.lateness_ns = 40 * kNsPerMs;
  f.world.RunFor(600 * kNsPerMs);
  EXPECT_EQ(f.client->stats().late_skipped, 8u);
  EXPECT_EQ(f.client->stats().sent, 3u);  // the slot at 235 ms only
  EXPECT_EQ(f.server->rejected_total(), 0u);
}

TEST(RigClientTest, StopCancelsEverything) {
  ClientFixture f;
  f.world.RunFor(500 * kNsPerMs);
  f.client->Stop();
  f.server->Stop();
  const auto sent = f.client->stats().sent;
  ASSERT_GT(sent, 0u);  // it was sending: "no more sent" below means something
  f.world.RunFor(2'000 * kNsPerMs);
  EXPECT_EQ(f.client->stats().sent, sent);
  EXPECT_EQ(f.world.pending(), 0u);
}

// frame_latency_ms: the reported capture time is the host receive time minus the known
// exposure-to-host latency, on the synchronized clock. The same run with 0 and with 12.5 ms
// reports capture times 12.5 ms apart (to the sync estimate's rate, < 1 us over 12.5 ms), and
// with 0 the capture time is the frame's host receive time (the fake's 30 Hz frames) on the
// server's clock.
TEST(RigClientTest, FrameLatencyIsSubtractedFromTheCaptureTime) {
  ClientFixture plain;
  ClientConfig config;
  config.frame_latency_ms = 12.5;
  ClientFixture late(config);
  plain.world.RunFor(2'000 * kNsPerMs);
  late.world.RunFor(2'000 * kNsPerMs);
  ASSERT_GE(plain.arrivals.size(), 25u);
  ASSERT_EQ(plain.arrivals.size(), late.arrivals.size());
  for (std::size_t i = 0; i < plain.arrivals.size(); ++i) {
    const MeasurementMessage& a = plain.arrivals[i].first;
    const MeasurementMessage& b = late.arrivals[i].first;
    ASSERT_EQ(a.cycle, b.cycle);
    ASSERT_EQ(a.frame_sequence, b.frame_sequence);
    EXPECT_NEAR(static_cast<double>(a.capture_time_ns - b.capture_time_ns), 12.5e6, 1e3) << i;
    // Without latency: the frame's receive time on the client clock, on the server's clock
    // within the sync error (80 us, as in BurstSynchronizesThenSendsInItsSlot).
    const TimeNs receive_host_ns =
        plain.driver.phase_ns + static_cast<TimeNs>(a.frame_sequence) * plain.driver.period_ns;
    const TimeNs receive_server_ns =
        plain.server_clock.HostAt(plain.client_clock.TrueAt(receive_host_ns));
    EXPECT_NEAR(static_cast<double>(a.capture_time_ns - receive_server_ns), 0.0, 80e3) << i;
  }
}

// max_frame_age_ms: a frame received more than this before the capture instant is missing,
// not sent. With 5 Hz frames (up to 200 ms old) and a 100 ms limit about half the cycles have
// no fresh frame; every frame that is sent is at most 100 ms old.
TEST(RigClientTest, FramesOlderThanTheLimitAreMissingNotSent) {
  ClientConfig config;
  config.max_frame_age_ms = 100.0;
  ClientFixture f(config);
  f.driver.period_ns = 200 * kNsPerMs;
  f.world.RunFor(6'000 * kNsPerMs);
  const RigClient::Stats stats = f.client->stats();
  ASSERT_EQ(stats.sent, f.arrivals.size());
  const Schedule& s = f.client->schedule();
  for (const auto& [m, arrival] : f.arrivals) {
    const TimeNs age_ns = s.CaptureInstant(m.cycle) - m.capture_time_ns;
    EXPECT_GE(age_ns, -20 * kNsPerUs) << m.cycle;  // the sync error
    EXPECT_LE(age_ns, 100 * kNsPerMs + 20 * kNsPerUs) << m.cycle;
  }
  // ~99 cycles handled in 6 s: 100 of every 200 ms of frame age are too old, half the cycles
  // (measured: 49 of 99; bound 45-55 %). The other half see a fresh frame, but a 200 ms frame
  // is fresh for one or two 60 ms cycles and goes out once: 30 frames in 6 s, each sent once
  // (frame sequences strictly increasing), the rest counted repeated.
  const double handled =
      static_cast<double>(stats.sent + stats.frames_missing + stats.frames_repeated);
  EXPECT_GE(handled, 95.0);
  EXPECT_GT(static_cast<double>(stats.frames_missing), 0.45 * handled);
  EXPECT_LT(static_cast<double>(stats.frames_missing), 0.55 * handled);
  EXPECT_GE(stats.sent, 29u);
  EXPECT_LE(stats.sent, 31u);
  EXPECT_GT(stats.frames_repeated, 10u);
  for (std::size_t i = 1; i < f.arrivals.size(); ++i) {
    EXPECT_GT(f.arrivals[i].first.frame_sequence, f.arrivals[i - 1].first.frame_sequence);
  }
  // With the default limit (100 ms too, but 30 Hz frames) nothing is missing.
  ClientFixture fresh;
  fresh.world.RunFor(2'000 * kNsPerMs);
  EXPECT_EQ(fresh.client->stats().frames_missing, 0u);
}

// max_outstanding_sync: only the newest requests are remembered; a late answer to a forgotten
// one is rejected, not fed to the estimator. Answers delayed 500 ms after a burst of 8
// requests 20 ms apart with a limit of 2: the first 6 answers are unmatched.
TEST(RigClientTest, AnswersToForgottenSyncRequestsAreRejected) {
  ClientConfig config;
  config.max_outstanding_sync = 2;
  config.sync.min_samples = 2;
  config.sync.burst_count = 8;
  ClientFixture f(config);
  f.network.delay_ns = [](const core::Endpoint&, const core::Endpoint& to) {
    return to.host == "k2" ? 500 * kNsPerMs : 100 * kNsPerUs;
  };
  f.world.RunFor(700 * kNsPerMs);
  const RigClient::Stats stats = f.client->stats();
  EXPECT_EQ(stats.sync_requests, 8u);
  EXPECT_EQ(stats.sync_responses, 2u);
  EXPECT_EQ(stats.rejected, 6u);
  EXPECT_TRUE(f.client->synchronized());  // from the two matched answers
  EXPECT_EQ(f.client->sync().accepted() + f.client->sync().rejected(), 2u);
}

// What an NTP server may answer besides time: leap 3 (unsynchronized) and stratum 16 are no
// samples; a RATE kiss doubles the poll interval; a DENY kiss stops the requests. A tampering
// link turns the server's answers into each in turn.
TEST(RigClientTest, UnsynchronizedAnswersAndKissesOfDeathAreHonoured) {
  for (const std::string kind : {"leap3", "stratum16", "RATE", "DENY"}) {
    ClientFixture f;
    f.network.tamper = [&](const core::Endpoint&, const core::Endpoint& to,
                           std::vector<std::uint8_t>& bytes) {
      if (to.host != "k2") return true;
      std::optional<NtpPacket> reply = DecodeNtp(bytes);
      if (!reply) return true;
      if (kind == "leap3") reply->leap = kNtpLeapUnsynchronized;
      if (kind == "stratum16") reply->stratum = 16;
      if (kind == "RATE" || kind == "DENY") {
        reply->stratum = 0;
        reply->reference_id = kind == "RATE" ? 0x52415445 : 0x44454E59;
      }
      const auto encoded = EncodeNtp(*reply);
      bytes.assign(encoded.begin(), encoded.end());
      return true;
    };
    f.world.RunFor(10'000 * kNsPerMs);
    const RigClient::Stats stats = f.client->stats();
    EXPECT_FALSE(f.client->synchronized()) << kind;
    EXPECT_EQ(stats.sync_responses, 0u) << kind;
    EXPECT_EQ(stats.sent, 0u) << kind;
    if (kind == "leap3" || kind == "stratum16") {
      // The burst of 8, then one per second: 8 + 9 in 10 s, every answer refused.
      EXPECT_EQ(stats.sync_requests, 17u) << kind;
      EXPECT_EQ(stats.sync_unsynchronized, 17u) << kind;
    } else if (kind == "RATE") {
      // The first kiss ends the burst, each doubles the interval: requests at 0, 20 ms (armed
      // before the kiss), 2.02 s, 6.02 s (the next at 22 s).
      EXPECT_EQ(stats.sync_kisses, stats.sync_requests) << kind;
      EXPECT_EQ(stats.sync_requests, 4u) << kind;
    } else {
      // The first answer is the last: no more requests after it.
      EXPECT_EQ(stats.sync_kisses, 1u) << kind;
      EXPECT_EQ(stats.sync_requests, 1u) << kind;
    }
  }
}

// The clock may sync to another NTP server than the rig's (ClientConfig::sync_server): here a
// second RigServer on another host, whose clock is the same as the first's.
TEST(RigClientTest, SyncsToTheNtpServerItIsGiven) {
  ClientConfig config;
  config.sync_server = {"timeserver", 123};
  ClientFixture f(config);
  testing::FakeTransport time_transport{f.network, {"timeserver", 123}, f.server_clock};
  ServerConfig time_config;
  time_config.geometry = f.geometry;
  time_config.ntp.stratum = 2;
  RigServer time_server(time_config, f.server_loop, time_transport);
  time_server.Start();
  // The burst (the first request left before this server started), as in
  // BurstSynchronizesThenSendsInItsSlot.
  f.world.RunFor(141 * kNsPerMs + 200 * kNsPerUs);
  EXPECT_TRUE(f.client->synchronized());
  EXPECT_EQ(time_server.stats().sync_answered, 7u);
  EXPECT_EQ(f.server->stats().sync_answered, 0u);
  EXPECT_LE(std::abs(f.client->SyncedNowNs() - f.server_clock.NowNs()), 5 * kNsPerUs);
}

TEST(RigClientTest, RejectsBadConfiguration) {
  testing::FakeWorld world;
  testing::FakeClock clock(world);
  testing::FakeLoop loop(world, clock);
  testing::FakeNetwork network(world);
  testing::FakeTransport transport(network, {"c", 1}, clock);
  testing::FakeSensorDriver driver(testing::PaperLikeGeometry().sensors[0], clock, {});
  ClientConfig config;
  config.sensor_index = 3;  // of 3 clients
  EXPECT_THROW(RigClient(config, loop, transport, driver), std::invalid_argument);
  config.sensor_index = 0;
  config.measurement.patch_px = 0;
  EXPECT_THROW(RigClient(config, loop, transport, driver), std::invalid_argument);
  config.measurement.patch_px = 20;
  config.schedule.slot_ms = 0.0;
  EXPECT_THROW(RigClient(config, loop, transport, driver), std::invalid_argument);
  config.schedule.slot_ms = 15.0;
  config.sync.burst_count = 0;
  EXPECT_THROW(RigClient(config, loop, transport, driver), std::invalid_argument);
  config.sync.burst_count = 8;
  config.max_outstanding_sync = 0;
  EXPECT_THROW(RigClient(config, loop, transport, driver), std::invalid_argument);
  config.max_outstanding_sync = 1;
  config.frame_latency_ms = 1000.5;
  EXPECT_THROW(RigClient(config, loop, transport, driver), std::invalid_argument);
  config.frame_latency_ms = 1000.0;  // the bound itself
  EXPECT_NO_THROW(RigClient(config, loop, transport, driver));
  // The problems name the nested field as the scenario file does.
  config.sync.window_size = 3;
  ASSERT_EQ(config.Problems().size(), 1u);
  EXPECT_EQ(config.Problems()[0].field, "sync.window_size");
  try {
    RigClient client(config, loop, transport, driver);
    ADD_FAILURE() << "window_size 3 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "rig client : 'sync.window_size' must be at least min_samples (4), got 3");
  }
}

}  // namespace
}  // namespace trigait::rig
