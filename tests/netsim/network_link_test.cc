// The link model of netsim/network.h beyond single deliveries: reordering by jitter, what
// SetLink changes and what it leaves alone, the queue limit at its boundary, and the Stats
// identity throughout a busy run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "netsim/network.h"

namespace trigait::netsim {
namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::kNsPerUs;
using core::TimeNs;

// A payload carrying a 32-bit index, and its inverse.
std::vector<std::uint8_t> IndexPayload(std::uint32_t index) {
  return {static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8),
          static_cast<std::uint8_t>(index >> 16), static_cast<std::uint8_t>(index >> 24)};
}
std::uint32_t IndexOf(const core::Datagram& datagram) {
  const auto& p = datagram.payload;
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

// Sends `count` datagrams a -> b on `link`, datagram i at true time i * spacing_ns, and returns
// the indices in arrival order.
std::vector<std::uint32_t> ArrivalOrder(const LinkConfig& link, std::uint64_t seed, int count,
                                        TimeNs spacing_ns) {
  Simulator simulator;
  Network network(simulator, seed);
  Host& a = network.AddHost("a", ClockConfig{});
  Host& b = network.AddHost("b", ClockConfig{});
  network.SetLink("a", "b", link);
  core::Transport& sender = a.OpenTransport(1);
  std::vector<std::uint32_t> arrivals;
  b.OpenTransport(2).SetReceiveHandler(
      [&](const core::Datagram& d) { arrivals.push_back(IndexOf(d)); });
  for (int i = 0; i < count; ++i) {
    const auto index = static_cast<std::uint32_t>(i);
    simulator.ScheduleAt(i * spacing_ns, [&sender, index] {
      EXPECT_TRUE(sender.SendTo({"b", 2}, IndexPayload(index)));
    });
  }
  simulator.RunUntil(100 * kNsPerS);
  return arrivals;
}

// How many consecutive pairs (i, i + 1) arrived the other way round.
int SwappedNeighbours(const std::vector<std::uint32_t>& arrivals) {
  std::vector<std::size_t> position(arrivals.size());
  for (std::size_t k = 0; k < arrivals.size(); ++k) position[arrivals[k]] = k;
  int swapped = 0;
  for (std::size_t i = 0; i + 1 < position.size(); ++i) swapped += position[i + 1] < position[i];
  return swapped;
}

// P(D1 > D2 + spacing) for independent log-normal delays D1, D2 of mean `mean_ms` and std
// `jitter_ms`: datagram i + 1, sent `spacing_ms` after datagram i, arrives first. Computed here
// from the log-normal's definition (lognormal.h), by Simpson's rule over D2 = exp(mu + sigma z):
//   P = integral phi(z) Q((ln(exp(mu + sigma z) + spacing) - mu) / sigma) dz,  Q = 1 - Phi.
double SwapProbability(double mean_ms, double jitter_ms, double spacing_ms) {
  const double sigma_squared = std::log(1.0 + (jitter_ms / mean_ms) * (jitter_ms / mean_ms));
  const double sigma = std::sqrt(sigma_squared);
  const double mu = std::log(mean_ms) - 0.5 * sigma_squared;
  const auto q = [](double x) { return 0.5 * std::erfc(x / std::numbers::sqrt2); };
  constexpr int kSteps = 4000;
  constexpr double kLow = -8.0, kHigh = 8.0;
  const double h = (kHigh - kLow) / kSteps;
  double sum = 0.0;
  for (int i = 0; i <= kSteps; ++i) {
    const double z = kLow + i * h;
    const double weight = (i == 0 || i == kSteps) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    const double phi = std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi);
    sum += weight * phi * q((std::log(std::exp(mu + sigma * z) + spacing_ms) - mu) / sigma);
  }
  return sum * h / 3.0;
}

TEST(NetworkLinkTest, JitterReordersCloseDatagramsAtTheDelayModelsRate) {
  // 20000 datagrams at each spacing on a 0.2 ms / 0.05 ms link. The count of swapped
  // neighbours has mean (n - 1) P(spacing); neighbouring pairs share a delay and are negatively
  // correlated (one decreasing, one increasing in it), so the binomial sd
  // sqrt(n P (1 - P)) bounds the count's sd: bound 5 of those (P = 0.5: 10000 +/- 354; 10 us:
  // 8806 +/- 351; 50 us: 4577 +/- 297; 100 us: 1498 +/- 186; 200 us: 84 +/- 46).
  // (Sent all at once, 20000 exceed the default queue limit of 10000: raised here.)
  const LinkConfig link{.delay_ms_mean = 0.2, .delay_ms_jitter = 0.05, .queue_limit = 100'000};
  constexpr int kCount = 20'000;
  for (const TimeNs spacing_ns :
       {TimeNs{0}, 10 * kNsPerUs, 50 * kNsPerUs, 100 * kNsPerUs, 200 * kNsPerUs}) {
    const std::vector<std::uint32_t> arrivals = ArrivalOrder(link, 17, kCount, spacing_ns);
    ASSERT_EQ(arrivals.size(), static_cast<std::size_t>(kCount));
    const double p = SwapProbability(0.2, 0.05, core::NsToMs(spacing_ns));
    const double expected = (kCount - 1) * p;
    const double bound = 5.0 * std::sqrt(kCount * p * (1.0 - p));
    EXPECT_NEAR(SwappedNeighbours(arrivals), expected, bound)
        << "spacing " << spacing_ns << " ns, P = " << p;
  }
  // Sent 1 ms apart (20 jitters): a swap needs a delay 1 ms above another, P < 1e-10.
  EXPECT_EQ(SwappedNeighbours(ArrivalOrder(link, 17, kCount, kNsPerMs)), 0);
}

TEST(NetworkLinkTest, WithoutJitterNothingIsReordered) {
  // A constant delay keeps the send order at any spacing, simultaneous sends included (equal
  // arrival times run in insertion order), and with loss (which draws from the same stream).
  for (const TimeNs spacing_ns : {TimeNs{0}, TimeNs{1}, 7 * kNsPerUs}) {
    for (const double loss_pct : {0.0, 10.0}) {
      const std::vector<std::uint32_t> arrivals = ArrivalOrder(
          LinkConfig{.delay_ms_mean = 0.3, .delay_ms_jitter = 0.0, .loss_pct = loss_pct}, 17, 5000,
          spacing_ns);
      // 10 % loss of 5000: 500 lost expected, binomial sd 21, bound 5 sd.
      const double expected_arrivals = loss_pct == 0.0 ? 5000.0 : 4500.0;
      const double bound = loss_pct == 0.0 ? 0.0 : 106.0;
      ASSERT_NEAR(static_cast<double>(arrivals.size()), expected_arrivals, bound);
      for (std::size_t k = 1; k < arrivals.size(); ++k) {
        ASSERT_LT(arrivals[k - 1], arrivals[k])
            << "spacing " << spacing_ns << " ns, loss " << loss_pct << " %, arrival " << k;
      }
    }
  }
}

// Two hosts a -> b with a receiver that records (index, true arrival time).
struct Pair {
  explicit Pair(std::uint64_t seed) : network(simulator, seed) {
    network.AddHost("a", ClockConfig{});
    Host& b = network.AddHost("b", ClockConfig{});
    sender = &network.FindHost("a")->OpenTransport(1);
    b.OpenTransport(2).SetReceiveHandler([this](const core::Datagram& d) {
      arrivals.push_back(IndexOf(d));
      arrival_times_ns.push_back(simulator.now_ns());
    });
  }
  bool Send(std::uint32_t index) { return sender->SendTo({"b", 2}, IndexPayload(index)); }
  TimeNs ArrivalOf(std::uint32_t index) const {
    for (std::size_t k = 0; k < arrivals.size(); ++k) {
      if (arrivals[k] == index) return arrival_times_ns[k];
    }
    return -1;
  }

  Simulator simulator;
  Network network;
  core::Transport* sender = nullptr;
  std::vector<std::uint32_t> arrivals;
  std::vector<TimeNs> arrival_times_ns;
};

TEST(NetworkLinkTest, SetLinkChangesOnlyDatagramsSentAfterIt) {
  Pair pair(3);
  pair.network.SetLink("a", "b", LinkConfig{.delay_ms_mean = 10.0, .delay_ms_jitter = 0.0});
  for (std::uint32_t i = 0; i < 3; ++i) EXPECT_TRUE(pair.Send(i));  // at 0, 10 ms delay
  pair.simulator.RunUntil(kNsPerMs);
  // Total loss from 1 ms: the two sent now are lost at once (counted at the send), the three in
  // flight are not.
  pair.network.SetLink("a", "b",
                       LinkConfig{.delay_ms_mean = 1.0, .delay_ms_jitter = 0.0, .loss_pct = 100.0});
  EXPECT_TRUE(pair.Send(10));
  EXPECT_TRUE(pair.Send(11));
  EXPECT_EQ(pair.network.stats().lost, 2u);
  EXPECT_EQ(pair.network.in_flight(), 3u);
  pair.simulator.RunUntil(2 * kNsPerMs);
  // A fast lossless link from 2 ms: its datagram overtakes the three sent at 0.
  pair.network.SetLink("a", "b", LinkConfig{.delay_ms_mean = 2.0, .delay_ms_jitter = 0.0});
  EXPECT_TRUE(pair.Send(20));
  pair.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(pair.arrivals, (std::vector<std::uint32_t>{20, 0, 1, 2}));
  EXPECT_EQ(pair.arrival_times_ns,
            (std::vector<TimeNs>{4 * kNsPerMs, 10 * kNsPerMs, 10 * kNsPerMs, 10 * kNsPerMs}));
  EXPECT_EQ(pair.network.stats().lost, 2u);
  EXPECT_EQ(pair.network.stats().delivered, 4u);
}

TEST(NetworkLinkTest, InFlightDatagramsKeepTheirSampledDelays) {
  // 40 datagrams on a jittered link, then (variant) SetLink to another delay, loss and jitter
  // 1 ms later: the 40 arrive exactly when they do without the SetLink.
  const auto run = [](bool change_link) {
    Pair pair(12);
    pair.network.SetLink("a", "b", LinkConfig{.delay_ms_mean = 5.0, .delay_ms_jitter = 2.0});
    for (std::uint32_t i = 0; i < 40; ++i) EXPECT_TRUE(pair.Send(i));
    pair.simulator.RunUntil(kNsPerMs);
    if (change_link) {
      pair.network.SetLink(
          "a", "b", LinkConfig{.delay_ms_mean = 0.1, .delay_ms_jitter = 0.05, .loss_pct = 50.0});
    }
    pair.simulator.RunUntil(kNsPerS);
    std::vector<TimeNs> times;
    for (std::uint32_t i = 0; i < 40; ++i) times.push_back(pair.ArrivalOf(i));
    return times;
  };
  const std::vector<TimeNs> unchanged = run(false);
  const std::vector<TimeNs> changed = run(true);
  EXPECT_EQ(changed, unchanged);
  // The comparison has teeth: all 40 arrived, at sampled (different) times after 1 ms.
  for (const TimeNs t : unchanged) EXPECT_GT(t, kNsPerMs);
  EXPECT_GT(*std::max_element(unchanged.begin(), unchanged.end()) -
                *std::min_element(unchanged.begin(), unchanged.end()),
            kNsPerMs);
}

TEST(NetworkLinkTest, SetDefaultLinkChangesOnlyLaterSendsOnUnconfiguredLinks) {
  Pair pair(4);
  pair.network.SetDefaultLink(LinkConfig{.delay_ms_mean = 10.0, .delay_ms_jitter = 0.0});
  EXPECT_TRUE(pair.Send(0));
  pair.network.SetDefaultLink(LinkConfig{.delay_ms_mean = 1.0, .delay_ms_jitter = 0.0});
  EXPECT_TRUE(pair.Send(1));
  pair.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(pair.arrivals, (std::vector<std::uint32_t>{1, 0}));
  EXPECT_EQ(pair.arrival_times_ns, (std::vector<TimeNs>{kNsPerMs, 10 * kNsPerMs}));
}

TEST(NetworkLinkTest, LoweringTheQueueLimitKeepsWhatIsInFlight) {
  Pair pair(5);
  pair.network.SetLink("a", "b", LinkConfig{.delay_ms_mean = 10.0, .delay_ms_jitter = 0.0});
  for (std::uint32_t i = 0; i < 6; ++i) EXPECT_TRUE(pair.Send(i));
  // A limit below the 6 in flight: nothing in flight is dropped, new sends overflow until
  // fewer than 2 are in flight.
  pair.network.SetLink("a", "b",
                       LinkConfig{.delay_ms_mean = 1.0, .delay_ms_jitter = 0.0, .queue_limit = 2});
  EXPECT_TRUE(pair.Send(100));  // accepted by SendTo, dropped by the full queue
  EXPECT_EQ(pair.network.stats().overflow, 1u);
  EXPECT_EQ(pair.network.in_flight(), 6u);
  pair.simulator.RunUntil(20 * kNsPerMs);
  EXPECT_EQ(pair.arrivals, (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(pair.Send(200));
  EXPECT_TRUE(pair.Send(201));
  EXPECT_TRUE(pair.Send(202));  // the third in flight: over the limit of 2
  EXPECT_EQ(pair.network.stats().overflow, 2u);
  pair.simulator.RunUntil(kNsPerS);
  EXPECT_EQ(pair.arrivals, (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5, 200, 201}));
}

TEST(NetworkLinkTest, QueueLimitAtItsBoundaryPerDirection) {
  Simulator simulator;
  Network network(simulator, 6);
  network.SetDefaultLink(LinkConfig{.delay_ms_mean = 1.0, .delay_ms_jitter = 0.0});
  Host& a = network.AddHost("a", ClockConfig{});
  Host& b = network.AddHost("b", ClockConfig{});
  network.AddHost("c", ClockConfig{});
  network.SetLink("a", "b",
                  LinkConfig{.delay_ms_mean = 1.0, .delay_ms_jitter = 0.0, .queue_limit = 3});
  core::Transport& from_a = a.OpenTransport(1);
  core::Transport& from_b = b.OpenTransport(1);
  // Exactly 3 fit; the 4th and 5th overflow.
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(from_a.SendTo({"b", 9}, IndexPayload(0)));
  EXPECT_EQ(network.stats().overflow, 2u);
  EXPECT_EQ(network.in_flight(), 3u);
  // The limit is a -> b's alone: b -> a, a -> c and a -> a still take datagrams.
  EXPECT_TRUE(from_b.SendTo({"a", 9}, IndexPayload(0)));
  EXPECT_TRUE(from_a.SendTo({"c", 9}, IndexPayload(0)));
  EXPECT_TRUE(from_a.SendTo({"a", 9}, IndexPayload(0)));
  EXPECT_EQ(network.stats().overflow, 2u);
  EXPECT_EQ(network.in_flight(), 6u);
  // One ns before the arrivals the queue is still full; at the arrival time it is empty.
  simulator.RunUntil(kNsPerMs - 1);
  EXPECT_TRUE(from_a.SendTo({"b", 9}, IndexPayload(0)));
  EXPECT_EQ(network.stats().overflow, 3u);
  simulator.RunUntil(kNsPerMs);
  EXPECT_EQ(network.in_flight(), 0u);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(from_a.SendTo({"b", 9}, IndexPayload(0)));
  EXPECT_EQ(network.stats().overflow, 3u);
  EXPECT_EQ(network.in_flight(), 3u);
  // Nothing listens on port 9: every accepted datagram ends undeliverable.
  simulator.RunUntil(kNsPerS);
  const Network::Stats s = network.stats();
  EXPECT_EQ(s.sent, 12u);
  EXPECT_EQ(s.undeliverable, 9u);
  EXPECT_EQ(s.delivered, 0u);
}

TEST(NetworkLinkTest, LostDatagramsDoNotOccupyTheQueue) {
  Pair pair(7);
  pair.network.SetLink(
      "a", "b",
      LinkConfig{
          .delay_ms_mean = 1.0, .delay_ms_jitter = 0.0, .loss_pct = 100.0, .queue_limit = 1});
  for (std::uint32_t i = 0; i < 50; ++i) EXPECT_TRUE(pair.Send(i));
  EXPECT_EQ(pair.network.stats().lost, 50u);
  EXPECT_EQ(pair.network.stats().overflow, 0u);
  EXPECT_EQ(pair.network.in_flight(), 0u);
}

// Checks the documented identity of Network::Stats.
::testing::AssertionResult StatsBalance(const Network& network) {
  const Network::Stats s = network.stats();
  const std::uint64_t accounted =
      s.delivered + s.lost + s.overflow + (s.undeliverable - s.unknown_host) + network.in_flight();
  if (s.unknown_host <= s.undeliverable && s.sent == accounted) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "sent " << s.sent << " != delivered " << s.delivered << " + lost " << s.lost
         << " + overflow " << s.overflow << " + (undeliverable " << s.undeliverable
         << " - unknown_host " << s.unknown_host << ") + in_flight " << network.in_flight();
}

struct BusyRunResult {
  Network::Stats stats;
  std::uint64_t trace_hash = 0;
  std::uint64_t max_in_flight = 0;
  std::uint64_t checks = 0;
};

// Four hosts with jittered, lossy, bounded links send bursts to each other from their own
// timers (and echo some datagrams from their handlers), including datagrams to a port nobody
// opened, to a socket without a handler, to an unknown host and of an oversize payload. The
// identity is checked after every send, in every handler and after every simulator event;
// the test's own counts of accepted and refused sends and of deliveries must match Stats.
BusyRunResult RunBusy(std::uint64_t seed) {
  Simulator simulator;
  Network network(simulator, seed);
  network.SetDefaultLink(LinkConfig{.delay_ms_mean = 0.5, .delay_ms_jitter = 0.3, .loss_pct = 5.0});
  const std::vector<std::string> names = {"a", "b", "c", "d"};
  for (const std::string& name : names) {
    network.AddHost(name, ClockConfig{.offset_ms = 3.0,
                                      .drift_ppm = 20.0,
                                      .wakeup_latency_us_mean = 40.0,
                                      .wakeup_latency_us_std = 30.0});
  }
  network.SetLink(
      "a", "b",
      LinkConfig{.delay_ms_mean = 3.0, .delay_ms_jitter = 2.0, .loss_pct = 20.0, .queue_limit = 4});
  network.SetLink("c", "a",
                  LinkConfig{.delay_ms_mean = 2.0, .delay_ms_jitter = 1.5, .queue_limit = 3});
  network.SetLink("b", "c",
                  LinkConfig{.delay_ms_mean = 0.2, .delay_ms_jitter = 0.1, .loss_pct = 50.0});
  BusyRunResult result;
  std::uint64_t accepted = 0, refused = 0, handled = 0;
  const auto check = [&] {
    ++result.checks;
    EXPECT_TRUE(StatsBalance(network));
    result.max_in_flight = std::max(result.max_in_flight, network.in_flight());
  };
  // The choice of destinations is the test's own stream, the same for every network seed.
  core::Rng choice(2024);
  std::vector<core::Transport*> sockets;
  for (const std::string& name : names)
    sockets.push_back(&network.FindHost(name)->OpenTransport(7));
  network.FindHost("d")->OpenTransport(8);  // open, never a handler
  const auto send = [&](core::Transport& from, const core::Endpoint& to, std::size_t bytes) {
    const bool ok = from.SendTo(to, std::vector<std::uint8_t>(bytes, 0x5a));
    (ok ? accepted : refused) += 1;
    check();
  };
  for (std::size_t h = 0; h < sockets.size(); ++h) {
    core::Transport& socket = *sockets[h];
    socket.SetReceiveHandler([&, h](const core::Datagram& d) {
      ++handled;
      check();
      // Echo every third datagram back (from inside the delivery).
      if (d.payload.size() % 3 == 0) send(*sockets[h], d.source, d.payload.size() + 1);
    });
  }
  // Each host: a burst every 1 ms of its own clock for 0.5 s.
  std::vector<std::function<void()>> bursts(names.size());
  for (std::size_t h = 0; h < names.size(); ++h) {
    Host* host = network.FindHost(names[h]);
    bursts[h] = [&, h, host] {
      const int burst = 1 + static_cast<int>(choice.NextU64() % 6);
      for (int k = 0; k < burst; ++k) {
        const std::uint64_t pick = choice.NextU64() % 100;
        const std::string& to = names[choice.NextU64() % names.size()];
        if (pick < 3) {
          send(*sockets[h], {"nowhere", 7}, 10);  // unknown host: refused
        } else if (pick < 5) {
          send(*sockets[h], {to, 7}, core::Transport::kMaxPayloadBytes + 1);  // refused
        } else if (pick < 10) {
          send(*sockets[h], {to, 99}, 10);  // no socket there: undeliverable on arrival
        } else if (pick < 13) {
          send(*sockets[h], {"d", 8}, 10);  // a socket without a handler
        } else {
          send(*sockets[h], {to, 7}, 1 + choice.NextU64() % 200);
        }
      }
      if (simulator.now_ns() < 500 * kNsPerMs) host->loop().CallAfter(kNsPerMs, bursts[h]);
    };
    host->loop().CallAfter(kNsPerMs, bursts[h]);
  }
  // Run event by event, checking between events.
  while (simulator.RunNext()) check();
  EXPECT_EQ(network.in_flight(), 0u);
  const Network::Stats s = network.stats();
  EXPECT_EQ(s.sent, accepted);
  EXPECT_EQ(s.rejected + s.unknown_host, refused);
  EXPECT_EQ(s.delivered, handled);
  result.stats = s;
  result.trace_hash = simulator.trace_hash();
  return result;
}

TEST(NetworkLinkTest, StatsIdentityHoldsThroughoutABusyRun) {
  const BusyRunResult r = RunBusy(31);
  // Every term of the identity was exercised, with many datagrams in flight at once.
  EXPECT_GT(r.stats.sent, 3000u);
  EXPECT_GT(r.stats.delivered, 1000u);
  EXPECT_GT(r.stats.lost, 100u);
  EXPECT_GT(r.stats.overflow, 10u);
  EXPECT_GT(r.stats.undeliverable - r.stats.unknown_host, 100u);
  EXPECT_GT(r.stats.unknown_host, 10u);
  EXPECT_GT(r.stats.rejected, 10u);
  EXPECT_GT(r.max_in_flight, 10u);
  EXPECT_GT(r.checks, 10'000u);
}

TEST(NetworkLinkTest, BusyRunIsDeterministicBySeed) {
  const BusyRunResult first = RunBusy(31);
  const BusyRunResult again = RunBusy(31);
  const BusyRunResult other = RunBusy(32);
  EXPECT_EQ(first.trace_hash, again.trace_hash);
  EXPECT_EQ(first.stats.lost, again.stats.lost);
  EXPECT_EQ(first.stats.overflow, again.stats.overflow);
  EXPECT_EQ(first.stats.delivered, again.stats.delivered);
  // Another network seed: other delays and losses (the destinations are the test's, fixed).
  EXPECT_NE(first.trace_hash, other.trace_hash);
  EXPECT_NE(first.stats.lost, other.stats.lost);
}

}  // namespace
}  // namespace trigait::netsim
