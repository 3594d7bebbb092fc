// Faults on the network (netsim/network.h: LinkFault) and on a host's clock (Host::StepClock,
// Host::SetClockDriftPpm). Statistical tests state their bounds; every test is seeded.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "netsim/network.h"

namespace trigait::netsim {
namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::TimeNs;

// A fault of `kind` over [start, end) true ns, with `adjust` setting its other fields.
LinkFault MakeFault(LinkFault::Kind kind, TimeNs start_ns, TimeNs end_ns,
                    const std::function<void(LinkFault&)>& adjust = nullptr) {
  LinkFault fault;
  fault.kind = kind;
  fault.start_true_ns = start_ns;
  fault.end_true_ns = end_ns;
  if (adjust) adjust(fault);
  return fault;
}

// The same on the links of one host only.
LinkFault MakeHostFault(LinkFault::Kind kind, TimeNs start_ns, TimeNs end_ns, std::string host) {
  LinkFault fault = MakeFault(kind, start_ns, end_ns);
  fault.host = std::move(host);
  return fault;
}

// Two hosts, a -> b on a constant 1 ms link, with a receiver that records true arrival times
// and payload numbers (one byte each).
struct TwoHosts {
  Simulator simulator;
  Network network{simulator, 11};
  Host& a = network.AddHost("a", ClockConfig{});
  Host& b = network.AddHost("b", ClockConfig{});
  core::Transport& from = a.OpenTransport(1);
  core::Transport& to = b.OpenTransport(2);
  std::vector<TimeNs> arrivals_ns;
  std::vector<int> numbers;
  TwoHosts() {
    network.SetDefaultLink(LinkConfig{.delay_ms_mean = 1.0, .delay_ms_jitter = 0.0});
    to.SetReceiveHandler([this](const core::Datagram& d) {
      arrivals_ns.push_back(simulator.now_ns());
      numbers.push_back(d.payload.empty() ? -1 : d.payload[0]);
    });
  }
  // Sends `count` datagrams of `bytes` bytes, one every `interval_ns`, from true time `start`.
  void SendEvery(int count, TimeNs start_ns, TimeNs interval_ns, std::size_t bytes = 1) {
    for (int i = 0; i < count; ++i) {
      simulator.ScheduleAt(start_ns + i * interval_ns, [this, i, bytes] {
        std::vector<std::uint8_t> payload(bytes, static_cast<std::uint8_t>(i % 256));
        from.SendTo({"b", 2}, payload);
      });
    }
  }
  // The identity of Network::Stats.
  void ExpectStatsIdentity() const {
    const Network::Stats s = network.stats();
    EXPECT_EQ(s.sent + s.duplicated, s.delivered + s.lost + s.burst_lost + s.partitioned +
                                         s.overflow + (s.undeliverable - s.unknown_host) +
                                         network.in_flight());
  }
};

TEST(NetworkFaultTest, PartitionDropsEverythingOnTheHostsLinksForItsIntervalOnly) {
  TwoHosts t;
  t.network.AddFault(
      MakeHostFault(LinkFault::Kind::kPartition, 100 * kNsPerMs, 300 * kNsPerMs, "b"));
  t.SendEvery(50, 0, 10 * kNsPerMs);  // 0, 10, ..., 490 ms
  t.simulator.RunUntil(kNsPerS);
  // Sent at 100..290 ms: 20 dropped; the rest delivered.
  EXPECT_EQ(t.network.stats().partitioned, 20U);
  EXPECT_EQ(t.network.fault_stats(0).dropped, 20U);
  EXPECT_EQ(t.network.fault_stats(0).seen, 20U);
  EXPECT_EQ(t.arrivals_ns.size(), 30U);
  for (const TimeNs arrival : t.arrivals_ns) {
    EXPECT_FALSE(arrival > 100 * kNsPerMs && arrival <= 300 * kNsPerMs) << arrival;
  }
  t.ExpectStatsIdentity();
}

TEST(NetworkFaultTest, AFaultOnAnotherHostLeavesThisLinkAlone) {
  TwoHosts t;
  t.network.AddHost("c", ClockConfig{});
  t.network.AddFault(MakeHostFault(LinkFault::Kind::kPartition, 0, kNsPerS, "c"));
  t.SendEvery(10, 0, kNsPerMs);
  t.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(t.arrivals_ns.size(), 10U);
  EXPECT_EQ(t.network.fault_stats(0).seen, 0U);
}

TEST(NetworkFaultTest, BurstLossHasTheGilbertElliottRateAndBurstLength) {
  TwoHosts t;
  // p = 5 %, r = 25 %: bad share p / (p + r) = 1/6, every bad datagram lost: loss 16.7 %,
  // mean burst 1 / r = 4 datagrams.
  t.network.AddFault(MakeFault(LinkFault::Kind::kBurstLoss, 0, 100 * kNsPerS, [](LinkFault& f) {
    f.good_to_bad_pct = 5.0;
    f.bad_to_good_pct = 25.0;
  }));
  const int count = 20000;
  t.SendEvery(count, 0, kNsPerMs);
  t.simulator.RunUntil(30 * kNsPerS);
  // Burst lengths from the gaps in the received numbers (mod 256: gaps are far shorter).
  const std::size_t delivered = t.arrivals_ns.size();
  const double loss = 1.0 - static_cast<double>(delivered) / count;
  // Correlated losses (bursts of 4) widen the binomial std of 0.26 points at n = 20000 to
  // about 0.6; bound 2 points.
  EXPECT_NEAR(loss, 1.0 / 6.0, 0.02);
  EXPECT_EQ(t.network.stats().burst_lost, static_cast<std::uint64_t>(count) - delivered);
  // Runs of lost datagrams: numbers jump by more than one.
  int bursts = 0;
  int lost_in_bursts = 0;
  for (std::size_t i = 1; i < t.numbers.size(); ++i) {
    const int gap = (t.numbers[i] - t.numbers[i - 1] + 256) % 256 - 1;
    if (gap > 0) {
      ++bursts;
      lost_in_bursts += gap;
    }
  }
  const double mean_burst = static_cast<double>(lost_in_bursts) / bursts;
  // Geometric with mean 4 over ~830 bursts: std of the mean ~0.12; bound 0.5.
  EXPECT_NEAR(mean_burst, 4.0, 0.5);
  t.ExpectStatsIdentity();
}

TEST(NetworkFaultTest, DuplicatesArriveTwiceAndAreCounted) {
  TwoHosts t;
  t.network.AddFault(MakeFault(LinkFault::Kind::kDuplicate, 0, 100 * kNsPerS,
                               [](LinkFault& f) { f.duplicate_pct = 20.0; }));
  t.SendEvery(5000, 0, kNsPerMs);
  t.simulator.RunUntil(10 * kNsPerS);
  const std::uint64_t duplicated = t.network.stats().duplicated;
  // Binomial(5000, 0.2): mean 1000, std 28; bound 5 std.
  EXPECT_NEAR(static_cast<double>(duplicated), 1000.0, 140.0);
  EXPECT_EQ(t.arrivals_ns.size(), 5000U + duplicated);
  EXPECT_EQ(t.network.fault_stats(0).duplicated, duplicated);
  t.ExpectStatsIdentity();
}

TEST(NetworkFaultTest, ReorderedDatagramsAreOvertakenByLaterOnes) {
  TwoHosts t;
  t.network.AddFault(MakeFault(LinkFault::Kind::kReorder, 0, 100 * kNsPerS, [](LinkFault& f) {
    f.reorder_pct = 10.0;
    f.extra_delay_ms = 3.5;
  }));
  t.SendEvery(2000, 0, kNsPerMs);
  t.simulator.RunUntil(10 * kNsPerS);
  ASSERT_EQ(t.arrivals_ns.size(), 2000U);
  // A held-back datagram arrives after the three sent after it (3.5 ms at 1 ms spacing).
  int out_of_order = 0;
  for (std::size_t i = 1; i < t.numbers.size(); ++i) {
    if ((t.numbers[i] - t.numbers[i - 1] + 256) % 256 > 128) ++out_of_order;
  }
  const std::uint64_t delayed = t.network.fault_stats(0).delayed;
  // Binomial(2000, 0.1): 200 +/- 13; bound 5 std. Each held-back one is out of order once.
  EXPECT_NEAR(static_cast<double>(delayed), 200.0, 67.0);
  EXPECT_GT(out_of_order, static_cast<int>(delayed) * 8 / 10);
  EXPECT_LE(out_of_order, static_cast<int>(delayed));
}

TEST(NetworkFaultTest, BandwidthLimitSerializesAndDropsBeyondTheQueue) {
  TwoHosts t;
  // 1000-byte datagrams every 1 ms (8 Mbit/s) into a 4 Mbit/s link with a 20 kB queue: it
  // carries one per 2 ms, the queue fills after ~40, then about every second one is dropped.
  t.network.AddFault(MakeFault(LinkFault::Kind::kBandwidth, 0, 100 * kNsPerS, [](LinkFault& f) {
    f.rate_kbit_s = 4000.0;
    f.queue_bytes = 20'000;
  }));
  t.SendEvery(1000, 0, kNsPerMs, 1000);
  t.simulator.RunUntil(20 * kNsPerS);
  // Arrivals 2 ms apart (plus the 1 ms link): the rate holds exactly.
  ASSERT_GT(t.arrivals_ns.size(), 100U);
  for (std::size_t i = 1; i < t.arrivals_ns.size(); ++i) {
    EXPECT_EQ(t.arrivals_ns[i] - t.arrivals_ns[i - 1], 2 * kNsPerMs) << i;
  }
  // 1 s of sending at twice the rate: about half dropped, plus the 20 queued ones carried.
  EXPECT_NEAR(static_cast<double>(t.arrivals_ns.size()), 500.0 + 20.0, 3.0);
  EXPECT_EQ(t.network.stats().overflow, 1000U - t.arrivals_ns.size());
  t.ExpectStatsIdentity();
}

TEST(NetworkFaultTest, TamperingFlipsOneBitOfTheChosenDatagrams) {
  TwoHosts t;
  t.network.AddFault(MakeFault(LinkFault::Kind::kTamper, 0, 100 * kNsPerS,
                               [](LinkFault& f) { f.tamper_pct = 25.0; }));
  std::vector<std::vector<std::uint8_t>> received;
  t.to.SetReceiveHandler([&](const core::Datagram& d) { received.push_back(d.payload); });
  const std::vector<std::uint8_t> sent(16, 0x5a);
  for (int i = 0; i < 2000; ++i) {
    t.simulator.ScheduleAt(i * kNsPerMs, [&] { t.from.SendTo({"b", 2}, sent); });
  }
  t.simulator.RunUntil(10 * kNsPerS);
  ASSERT_EQ(received.size(), 2000U);
  int changed = 0;
  for (const auto& payload : received) {
    int flipped_bits = 0;
    for (std::size_t i = 0; i < payload.size(); ++i) {
      flipped_bits += __builtin_popcount(static_cast<unsigned>(payload[i] ^ sent[i]));
    }
    EXPECT_LE(flipped_bits, 1);
    changed += flipped_bits;
  }
  // Binomial(2000, 0.25): 500 +/- 19; bound 5 std.
  EXPECT_NEAR(changed, 500, 97);
  EXPECT_EQ(static_cast<std::uint64_t>(changed), t.network.fault_stats(0).tampered);
}

TEST(NetworkFaultTest, ReplaysArriveAgainLater) {
  TwoHosts t;
  t.network.AddFault(MakeFault(LinkFault::Kind::kReplay, 0, 100 * kNsPerS, [](LinkFault& f) {
    f.replay_pct = 100.0;
    f.replay_delay_ms = 50.0;
  }));
  t.SendEvery(10, 0, 10 * kNsPerMs);
  t.simulator.RunUntil(kNsPerS);
  ASSERT_EQ(t.arrivals_ns.size(), 20U);
  // The copy of datagram i comes 50 ms after the original (both over the 1 ms link).
  for (int i = 0; i < 10; ++i) {
    const auto first = std::find(t.numbers.begin(), t.numbers.end(), i) - t.numbers.begin();
    const auto second =
        std::find(t.numbers.begin() + first + 1, t.numbers.end(), i) - t.numbers.begin();
    ASSERT_LT(second, 20);
    EXPECT_EQ(t.arrivals_ns[static_cast<std::size_t>(second)] -
                  t.arrivals_ns[static_cast<std::size_t>(first)],
              50 * kNsPerMs);
  }
  t.ExpectStatsIdentity();
}

TEST(NetworkFaultTest, OutsideItsIntervalAFaultChangesNothing) {
  // The link's own random draws are the same with or without a fault: a run with a fault in
  // [1 s, 2 s) delivers the datagrams sent before and after it at the same times as without.
  auto run = [](bool with_fault) {
    TwoHosts t;
    t.network.SetDefaultLink(LinkConfig{.delay_ms_mean = 1.0, .delay_ms_jitter = 0.5});
    if (with_fault) {
      t.network.AddFault(MakeFault(LinkFault::Kind::kBurstLoss, kNsPerS, 2 * kNsPerS));
    }
    t.SendEvery(3000, 0, kNsPerMs);
    t.simulator.RunUntil(10 * kNsPerS);
    std::vector<TimeNs> outside;
    for (const TimeNs arrival : t.arrivals_ns) {
      if (arrival < kNsPerS || arrival > 2 * kNsPerS + 10 * kNsPerMs) outside.push_back(arrival);
    }
    return outside;
  };
  EXPECT_EQ(run(true), run(false));
}

TEST(NetworkFaultTest, InvalidFaultsAreRefusedByName) {
  TwoHosts t;
  EXPECT_THROW(t.network.AddFault(MakeFault(LinkFault::Kind::kPartition, 5, 5)),
               std::invalid_argument);
  EXPECT_THROW(t.network.AddFault(MakeHostFault(LinkFault::Kind::kPartition, 0, 5, "nobody")),
               std::invalid_argument);
  try {
    t.network.AddFault(MakeFault(LinkFault::Kind::kBurstLoss, 0, 5,
                                 [](LinkFault& f) { f.good_to_bad_pct = 120.0; }));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("good_to_bad_pct"), std::string::npos) << e.what();
  }
}

TEST(NetworkFaultTest, AClosedSocketMakesArrivalsUndeliverable) {
  TwoHosts t;
  t.SendEvery(1, 0, kNsPerMs);
  t.simulator.RunUntil(kNsPerMs / 2);
  EXPECT_TRUE(t.b.CloseTransport(2));
  EXPECT_FALSE(t.b.CloseTransport(2));
  t.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(t.network.stats().undeliverable, 1U);
  // The port can be opened again.
  EXPECT_NO_THROW(t.b.OpenTransport(2));
}

// ---- clock faults ----

TEST(HostClockFaultTest, AStepMovesReadingsAndHostToTrueFollowsTheLatestSegment) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& host = network.AddHost("h", ClockConfig{.offset_ms = 10.0, .drift_ppm = 100.0});
  const HostClock& clock = host.clock();
  simulator.RunUntil(kNsPerS);
  const TimeNs before = clock.NowNs();
  EXPECT_EQ(before, 10 * kNsPerMs + kNsPerS + 100'000);
  host.StepClock(kNsPerS);
  EXPECT_EQ(clock.step_count(), 1U);
  EXPECT_EQ(clock.NowNs(), before + kNsPerS);
  // Readings after: 1 + 100 ppm per ns from the step on.
  simulator.RunUntil(2 * kNsPerS);
  EXPECT_EQ(clock.NowNs(), before + kNsPerS + kNsPerS + 100'000);
  // Times before the step keep their readings.
  EXPECT_EQ(clock.TrueToHost(kNsPerS / 2), 10 * kNsPerMs + kNsPerS / 2 + 50'000);
  // Inversion: in the gap the step jumped over, the step's instant; after it, exact.
  EXPECT_EQ(clock.HostToTrue(before + kNsPerS / 2), kNsPerS);
  EXPECT_EQ(clock.HostToTrue(clock.TrueToHost(1500 * kNsPerMs)), 1500 * kNsPerMs);
  EXPECT_EQ(clock.HostToTrue(clock.TrueToHost(300 * kNsPerMs)), 300 * kNsPerMs);
  // A backward step: readings overlap; the latest segment is chosen.
  host.StepClock(-3 * kNsPerS);
  EXPECT_EQ(clock.step_count(), 2U);
  const TimeNs after_back = clock.NowNs();
  EXPECT_EQ(after_back, before + 2 * kNsPerS + 100'000 - 3 * kNsPerS);
  simulator.RunUntil(3 * kNsPerS);
  EXPECT_EQ(clock.HostToTrue(clock.TrueToHost(2500 * kNsPerMs)), 2500 * kNsPerMs);
  for (TimeNs t = 0; t < 3 * kNsPerS; t += 7 * kNsPerMs + 13) {
    EXPECT_GE(clock.TrueToHost(clock.HostToTrue(clock.TrueToHost(t))), clock.TrueToHost(t));
  }
}

TEST(HostClockFaultTest, AFrequencyJumpIsContinuous) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& host = network.AddHost("h", ClockConfig{.drift_ppm = 20.0});
  simulator.RunUntil(kNsPerS);
  const TimeNs at_jump = host.clock().NowNs();
  host.SetClockDriftPpm(-500.0);
  EXPECT_EQ(host.clock().NowNs(), at_jump);
  EXPECT_EQ(host.clock().step_count(), 0U);
  EXPECT_DOUBLE_EQ(host.clock().drift_ppm_now(), -500.0);
  simulator.RunUntil(2 * kNsPerS);
  EXPECT_EQ(host.clock().NowNs(), at_jump + kNsPerS - 500'000);
  EXPECT_THROW(host.SetClockDriftPpm(2e5), std::invalid_argument);
  EXPECT_THROW(host.SetClockDriftPpm(std::nan("")), std::invalid_argument);
}

TEST(HostClockFaultTest, PendingTimersKeepTheirTrueTimeAcrossAStep) {
  // Timers on a monotonic base: a step moves their deadlines, not their wake-up instants.
  for (const TimeNs step_ns : {kNsPerS, -kNsPerS}) {
    Simulator simulator;
    Network network(simulator, 1);
    Host& host = network.AddHost("h", ClockConfig{});
    std::vector<TimeNs> fired_true;
    host.loop().CallAt(500 * kNsPerMs, [&] { fired_true.push_back(simulator.now_ns()); });
    host.loop().CallAt(800 * kNsPerMs, [&] { fired_true.push_back(simulator.now_ns()); });
    simulator.ScheduleAt(200 * kNsPerMs, [&] { host.StepClock(step_ns); });
    // A timer armed after the step, on the new readings: 100 ms from now.
    simulator.ScheduleAt(300 * kNsPerMs, [&] {
      host.loop().CallAfter(100 * kNsPerMs, [&] { fired_true.push_back(simulator.now_ns()); });
    });
    simulator.RunUntil(2 * kNsPerS);
    EXPECT_EQ(fired_true, (std::vector<TimeNs>{400 * kNsPerMs, 500 * kNsPerMs, 800 * kNsPerMs}))
        << step_ns;
  }
}

TEST(HostClockFaultTest, TimersFollowAFrequencyJump) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& host = network.AddHost("h", ClockConfig{});
  TimeNs fired_true = 0;
  TimeNs fired_host = 0;
  host.loop().CallAt(kNsPerS, [&] {
    fired_true = simulator.now_ns();
    fired_host = host.clock().NowNs();
  });
  // From 0.5 s on the clock gains 1000 ppm: 1 s on it comes 0.5 ms of host time early.
  simulator.ScheduleAt(500 * kNsPerMs, [&] { host.SetClockDriftPpm(1000.0); });
  simulator.RunUntil(2 * kNsPerS);
  // The first reading at or past the deadline (the 1.001 rate makes some ns unreadable).
  EXPECT_GE(fired_host, kNsPerS);
  EXPECT_LE(fired_host, kNsPerS + 1);
  EXPECT_NEAR(static_cast<double>(fired_true), 1e9 - 0.5e6 / 1.001, 2.0);
}

}  // namespace
}  // namespace trigait::netsim
