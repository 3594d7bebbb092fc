#include "netsim/network.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace trigait::netsim {
namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::kNsPerUs;
using core::TimeNs;

std::vector<std::uint8_t> Bytes(const std::string& text) {
  return std::vector<std::uint8_t>(text.begin(), text.end());
}

TEST(NetworkTest, DeliversWithSourceEndpointAndReceiverClockTime) {
  Simulator simulator;
  Network network(simulator, 1);
  network.SetDefaultLink(LinkConfig{.delay_ms_mean = 0.5, .delay_ms_jitter = 0.0});
  Host& a = network.AddHost("a", ClockConfig{});
  Host& b = network.AddHost("b", ClockConfig{.offset_ms = 100.0, .drift_ppm = 50.0});
  core::Transport& from = a.OpenTransport(7000);
  core::Transport& to = b.OpenTransport(8000);
  EXPECT_EQ(from.local_endpoint(), (core::Endpoint{"a", 7000}));
  std::vector<core::Datagram> received;
  std::vector<TimeNs> received_true;
  to.SetReceiveHandler([&](const core::Datagram& datagram) {
    received.push_back(datagram);
    received_true.push_back(simulator.now_ns());
  });
  simulator.RunUntil(kNsPerMs);
  EXPECT_TRUE(from.SendTo({"b", 8000}, Bytes("hello")));
  simulator.RunUntil(kNsPerS);
  ASSERT_EQ(received.size(), 1U);
  EXPECT_EQ(received[0].source, (core::Endpoint{"a", 7000}));
  EXPECT_EQ(received[0].payload, Bytes("hello"));
  EXPECT_EQ(received_true[0], kNsPerMs + 500 * kNsPerUs);
  EXPECT_EQ(received[0].receive_time_ns, b.clock().TrueToHost(kNsPerMs + 500 * kNsPerUs));
  const Network::Stats stats = network.stats();
  EXPECT_EQ(stats.sent, 1U);
  EXPECT_EQ(stats.delivered, 1U);
  EXPECT_EQ(stats.lost + stats.undeliverable + stats.overflow + stats.rejected, 0U);
  EXPECT_EQ(network.in_flight(), 0U);
}

TEST(NetworkTest, HostsAndPortsAreUnique) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& a = network.AddHost("a", ClockConfig{});
  EXPECT_THROW(network.AddHost("a", ClockConfig{}), std::invalid_argument);
  EXPECT_THROW(network.AddHost("", ClockConfig{}), std::invalid_argument);
  EXPECT_THROW(network.AddHost("bad", ClockConfig{.drift_ppm = std::nan("")}),
               std::invalid_argument);
  EXPECT_EQ(network.FindHost("a"), &a);
  EXPECT_EQ(network.FindHost("zz"), nullptr);
  a.OpenTransport(5000);
  EXPECT_THROW(a.OpenTransport(5000), std::invalid_argument);
  // Port 0 picks free ephemeral ports.
  EXPECT_EQ(a.OpenTransport(0).local_endpoint().port, Host::kFirstEphemeralPort);
  EXPECT_EQ(a.OpenTransport(0).local_endpoint().port, Host::kFirstEphemeralPort + 1);
}

TEST(NetworkTest, AccessorsAndHostOrder) {
  Simulator simulator;
  Network network(simulator, 77);
  EXPECT_EQ(network.seed(), 77u);
  EXPECT_EQ(&network.simulator(), &simulator);
  Host& c = network.AddHost("c", ClockConfig{.offset_ms = 2.0});
  Host& a = network.AddHost("a", ClockConfig{});
  EXPECT_EQ(network.hosts(), (std::vector<Host*>{&c, &a}));  // in the order added
  EXPECT_EQ(c.name(), "c");
  EXPECT_EQ(&c.host_loop(), &c.loop());
  EXPECT_EQ(&c.loop().clock(), &c.clock());
  EXPECT_EQ(c.clock().NowNs(), 2 * kNsPerMs);
  core::Transport& socket = c.OpenTransport(4000);
  EXPECT_EQ(c.FindTransport(4000), &socket);
  EXPECT_EQ(c.FindTransport(4001), nullptr);
  EXPECT_EQ(a.FindTransport(4000), nullptr);  // ports are per host
  // An unconfigured direction reports the default link.
  EXPECT_EQ(network.link("c", "a").delay_ms_mean, LinkConfig{}.delay_ms_mean);
  EXPECT_THROW(network.link("c", "nobody"), std::invalid_argument);
}

TEST(NetworkTest, EphemeralPortsRunOut) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& a = network.AddHost("a", ClockConfig{});
  a.OpenTransport(Host::kFirstEphemeralPort + 1);  // taken: port 0 skips it
  EXPECT_EQ(a.OpenTransport(0).local_endpoint().port, Host::kFirstEphemeralPort);
  EXPECT_EQ(a.OpenTransport(0).local_endpoint().port, Host::kFirstEphemeralPort + 2);
  // 49152..65535 are 16384 ports; three are taken, the rest go, then none is left.
  for (int i = 3; i < 16384; ++i) a.OpenTransport(0);
  EXPECT_NE(a.FindTransport(65535), nullptr);
  EXPECT_THROW(a.OpenTransport(0), std::invalid_argument);
  // Fixed ports below the ephemeral range still open.
  EXPECT_EQ(a.OpenTransport(80).local_endpoint().port, 80);
}

TEST(NetworkTest, ClearedHandlerMakesArrivalsUndeliverable) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& a = network.AddHost("a", ClockConfig{});
  core::Transport& socket = a.OpenTransport(1);
  int received = 0;
  socket.SetReceiveHandler([&](const core::Datagram&) { ++received; });
  EXPECT_TRUE(socket.SendTo({"a", 1}, Bytes("x")));
  simulator.RunUntil(kNsPerS);
  socket.SetReceiveHandler(nullptr);
  EXPECT_TRUE(socket.SendTo({"a", 1}, Bytes("y")));
  simulator.RunUntil(2 * kNsPerS);
  EXPECT_EQ(received, 1);
  EXPECT_EQ(network.stats().delivered, 1u);
  EXPECT_EQ(network.stats().undeliverable, 1u);
}

TEST(NetworkTest, HandlerMayReplaceItselfWhileRunning) {
  // The first handler installs a second one from inside its own call (it must stay alive until
  // it returns); later datagrams go to the second.
  Simulator simulator;
  Network network(simulator, 1);
  network.SetDefaultLink(LinkConfig{.delay_ms_mean = 0.5, .delay_ms_jitter = 0.0});  // in order
  Host& a = network.AddHost("a", ClockConfig{});
  core::Transport& socket = a.OpenTransport(1);
  std::vector<std::string> log;
  socket.SetReceiveHandler([&, tag = std::string("first")](const core::Datagram& d) {
    socket.SetReceiveHandler([&](const core::Datagram& later) {
      log.push_back("second:" + std::string(later.payload.begin(), later.payload.end()));
    });
    log.push_back(tag + ":" + std::string(d.payload.begin(), d.payload.end()));  // captures alive
  });
  for (const char* text : {"1", "2", "3"}) EXPECT_TRUE(socket.SendTo({"a", 1}, Bytes(text)));
  simulator.RunUntil(kNsPerS);
  EXPECT_EQ(log, (std::vector<std::string>{"first:1", "second:2", "second:3"}));
}

TEST(NetworkTest, UnknownDestinationsAreCountedUndeliverable) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& a = network.AddHost("a", ClockConfig{});
  Host& b = network.AddHost("b", ClockConfig{});
  core::Transport& socket = a.OpenTransport(1);
  core::Transport& unheard = b.OpenTransport(3);  // open, but no handler
  (void)unheard;
  // An unknown host cannot even be sent to; an unknown port is found out on arrival.
  EXPECT_FALSE(socket.SendTo({"nobody", 1}, Bytes("x")));
  EXPECT_TRUE(socket.SendTo({"b", 2}, Bytes("x")));
  EXPECT_TRUE(socket.SendTo({"b", 3}, Bytes("x")));
  simulator.RunUntil(kNsPerS);
  const Network::Stats stats = network.stats();
  EXPECT_EQ(stats.sent, 2U);
  EXPECT_EQ(stats.undeliverable, 3U);
  EXPECT_EQ(stats.unknown_host, 1U);
  EXPECT_EQ(stats.delivered, 0U);
}

TEST(NetworkTest, PortOpenedWhileInFlightReceives) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& a = network.AddHost("a", ClockConfig{});
  core::Transport& socket = a.OpenTransport(1);
  EXPECT_TRUE(socket.SendTo({"a", 2}, Bytes("late")));  // to itself, port not yet open
  int received = 0;
  a.OpenTransport(2).SetReceiveHandler([&](const core::Datagram&) { ++received; });
  simulator.RunUntil(kNsPerS);
  EXPECT_EQ(received, 1);
}

TEST(NetworkTest, OversizePayloadIsRejected) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& a = network.AddHost("a", ClockConfig{});
  core::Transport& socket = a.OpenTransport(1);
  int received = 0;
  socket.SetReceiveHandler([&](const core::Datagram& d) {
    ++received;
    EXPECT_EQ(d.payload.size(), core::Transport::kMaxPayloadBytes);
  });
  const std::vector<std::uint8_t> too_big(core::Transport::kMaxPayloadBytes + 1, 0xab);
  const std::vector<std::uint8_t> largest(core::Transport::kMaxPayloadBytes, 0xcd);
  EXPECT_FALSE(socket.SendTo({"a", 1}, too_big));
  EXPECT_TRUE(socket.SendTo({"a", 1}, largest));
  simulator.RunUntil(kNsPerS);
  EXPECT_EQ(received, 1);
  EXPECT_EQ(network.stats().rejected, 1U);
  EXPECT_EQ(network.stats().sent, 1U);
}

// Sends `count` datagrams a -> b, one every 10 us, and returns each one's delay in ms (or -1
// if lost), in send order.
std::vector<double> MeasureDelays(const LinkConfig& link, std::uint64_t seed, int count) {
  Simulator simulator;
  Network network(simulator, seed);
  Host& a = network.AddHost("a", ClockConfig{});
  Host& b = network.AddHost("b", ClockConfig{});
  network.SetLink("a", "b", link);
  core::Transport& sender = a.OpenTransport(1);
  std::vector<double> delays_ms(static_cast<std::size_t>(count), -1.0);
  std::vector<TimeNs> sent_at(static_cast<std::size_t>(count), 0);
  b.OpenTransport(2).SetReceiveHandler([&](const core::Datagram& d) {
    const std::size_t index =
        d.payload[0] | (std::size_t{d.payload[1]} << 8) | (std::size_t{d.payload[2]} << 16);
    delays_ms[index] = core::NsToMs(simulator.now_ns() - sent_at[index]);
  });
  for (int i = 0; i < count; ++i) {
    const auto index = static_cast<std::size_t>(i);
    simulator.ScheduleAt(i * 10 * kNsPerUs, [&, index] {
      sent_at[index] = simulator.now_ns();
      const std::vector<std::uint8_t> payload{static_cast<std::uint8_t>(index & 0xff),
                                              static_cast<std::uint8_t>((index >> 8) & 0xff),
                                              static_cast<std::uint8_t>(index >> 16)};
      sender.SendTo({"b", 2}, payload);
    });
  }
  simulator.RunUntil(100 * kNsPerS);
  return delays_ms;
}

TEST(NetworkTest, LinkDelayHasTheConfiguredMeanAndStd) {
  // 20000 log-normal delays, mean 0.2 ms, std 0.05 ms: standard error of the mean 0.05/141 =
  // 0.18 % of the mean, bound 2 %; the std's relative standard error ~0.6 %, bound 5 %.
  const std::vector<double> delays =
      MeasureDelays(LinkConfig{.delay_ms_mean = 0.2, .delay_ms_jitter = 0.05}, 11, 20'000);
  double sum = 0.0;
  double sum_squares = 0.0;
  for (const double d : delays) {
    ASSERT_GE(d, 0.0) << "a datagram was lost on a lossless link";
    sum += d;
    sum_squares += d * d;
  }
  const double mean = sum / static_cast<double>(delays.size());
  const double stddev = std::sqrt(sum_squares / static_cast<double>(delays.size()) - mean * mean);
  EXPECT_NEAR(mean, 0.2, 0.2 * 0.02);
  EXPECT_NEAR(stddev, 0.05, 0.05 * 0.05);
  // The shape is log-normal, not just its two moments: the median is exp(mu) =
  // mean / sqrt(1 + (std / mean)^2) = 0.19403 ms (a normal delay of these moments would have
  // 0.2). The sample median's standard error is 1 / (2 f(median) sqrt(n)) = 0.00043 ms (f =
  // 8.2 / ms there): bound 5 standard errors, 0.0022 ms; 0.2 is 14 standard errors off.
  std::vector<double> sorted = delays;
  std::sort(sorted.begin(), sorted.end());
  const double median = 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
  EXPECT_NEAR(median, 0.2 / std::sqrt(1.0 + 0.0625), 0.0022);
}

TEST(NetworkTest, ConstantDelayWithoutJitter) {
  const std::vector<double> delays =
      MeasureDelays(LinkConfig{.delay_ms_mean = 0.75, .delay_ms_jitter = 0.0}, 3, 100);
  for (const double d : delays) EXPECT_NEAR(d, 0.75, 1e-9);
}

TEST(NetworkTest, LossRateMatches) {
  // 20000 datagrams at 5 % loss: binomial std = sqrt(20000 * 0.05 * 0.95) = 30.8 datagrams,
  // bound +/- 150 (4.9 sigma).
  const std::vector<double> delays = MeasureDelays(
      LinkConfig{.delay_ms_mean = 0.2, .delay_ms_jitter = 0.05, .loss_pct = 5.0}, 5, 20'000);
  const auto lost = std::count(delays.begin(), delays.end(), -1.0);
  EXPECT_NEAR(static_cast<double>(lost), 1000.0, 150.0);
}

TEST(NetworkTest, LinksAreDirectedAndDefaulted) {
  Simulator simulator;
  Network network(simulator, 1);
  network.AddHost("a", ClockConfig{});
  network.AddHost("b", ClockConfig{});
  network.SetDefaultLink(LinkConfig{.delay_ms_mean = 1.0, .delay_ms_jitter = 0.0});
  network.SetLink("a", "b", LinkConfig{.delay_ms_mean = 3.0, .delay_ms_jitter = 0.0});
  EXPECT_EQ(network.link("a", "b").delay_ms_mean, 3.0);
  EXPECT_EQ(network.link("b", "a").delay_ms_mean, 1.0);
  EXPECT_THROW(network.SetLink("a", "nobody", LinkConfig{}), std::invalid_argument);
  EXPECT_THROW(network.SetLink("a", "b", LinkConfig{.loss_pct = 101.0}), std::invalid_argument);
  EXPECT_THROW(network.SetDefaultLink(LinkConfig{.delay_ms_mean = -1.0}), std::invalid_argument);
  EXPECT_THROW(network.SetDefaultLink(LinkConfig{.delay_ms_mean = 0.0, .delay_ms_jitter = 1.0}),
               std::invalid_argument);
  EXPECT_THROW(network.SetDefaultLink(LinkConfig{.queue_limit = 0}), std::invalid_argument);
  // The failed calls changed nothing.
  EXPECT_EQ(network.link("a", "b").delay_ms_mean, 3.0);
  EXPECT_EQ(network.link("b", "a").delay_ms_mean, 1.0);
}

TEST(NetworkTest, FullLinkQueueDropsAndCounts) {
  Simulator simulator;
  Network network(simulator, 1);
  Host& a = network.AddHost("a", ClockConfig{});
  Host& b = network.AddHost("b", ClockConfig{});
  network.SetLink("a", "b",
                  LinkConfig{.delay_ms_mean = 10.0, .delay_ms_jitter = 0.0, .queue_limit = 100});
  core::Transport& sender = a.OpenTransport(1);
  int received = 0;
  b.OpenTransport(2).SetReceiveHandler([&](const core::Datagram&) { ++received; });
  for (int i = 0; i < 150; ++i) EXPECT_TRUE(sender.SendTo({"b", 2}, Bytes("x")));
  EXPECT_EQ(network.in_flight(), 100U);
  simulator.RunUntil(kNsPerS);
  EXPECT_EQ(received, 100);
  EXPECT_EQ(network.stats().overflow, 50U);
  // Once drained, the link takes datagrams again.
  EXPECT_TRUE(sender.SendTo({"b", 2}, Bytes("x")));
  simulator.RunUntil(2 * kNsPerS);
  EXPECT_EQ(received, 101);
  const Network::Stats s = network.stats();
  EXPECT_EQ(s.sent, s.delivered + s.lost + s.overflow + (s.undeliverable - s.unknown_host) +
                        network.in_flight());
}

// Production-style code that sees only the seams: answers every ping with a pong, and
// sends a new ping 1 ms (own clock) after each pong.
class PingPonger {
 public:
  PingPonger(core::EventLoop& loop, core::Transport& transport, bool starts, core::Endpoint peer)
      : loop_(loop), transport_(transport), peer_(std::move(peer)) {
    transport_.SetReceiveHandler([this](const core::Datagram& d) { OnDatagram(d); });
    if (starts) loop_.CallAfter(kNsPerMs, [this] { SendPing(); });
  }
  int rounds() const { return rounds_; }
  const std::vector<TimeNs>& rtts_ns() const { return rtts_ns_; }

 private:
  void SendPing() {
    ping_sent_ns_ = loop_.clock().NowNs();
    transport_.SendTo(peer_, std::vector<std::uint8_t>{'p'});
  }
  void OnDatagram(const core::Datagram& datagram) {
    if (datagram.payload == std::vector<std::uint8_t>{'p'}) {
      transport_.SendTo(datagram.source, std::vector<std::uint8_t>{'P'});
      return;
    }
    ++rounds_;
    rtts_ns_.push_back(datagram.receive_time_ns - ping_sent_ns_);
    loop_.CallAfter(kNsPerMs, [this] { SendPing(); });
  }

  core::EventLoop& loop_;
  core::Transport& transport_;
  core::Endpoint peer_;
  TimeNs ping_sent_ns_ = 0;
  int rounds_ = 0;
  std::vector<TimeNs> rtts_ns_;
};

struct PingPongResult {
  int rounds;
  std::vector<TimeNs> rtts_ns;
  std::uint64_t trace_hash;
  Network::Stats stats;
};

PingPongResult RunPingPong(std::uint64_t seed) {
  Simulator simulator;
  Network network(simulator, seed);
  network.SetDefaultLink(LinkConfig{.delay_ms_mean = 0.3, .delay_ms_jitter = 0.1, .loss_pct = 0});
  Host& a = network.AddHost("a", ClockConfig{.offset_ms = 5.0,
                                             .drift_ppm = 80.0,
                                             .wakeup_latency_us_mean = 50.0,
                                             .wakeup_latency_us_std = 20.0});
  Host& b = network.AddHost("b", ClockConfig{.offset_ms = -3.0, .drift_ppm = -40.0});
  PingPonger pinger(a.loop(), a.OpenTransport(100), true, {"b", 200});
  PingPonger ponger(b.loop(), b.OpenTransport(200), false, {"a", 100});
  simulator.RunUntil(kNsPerS);
  return {pinger.rounds(), pinger.rtts_ns(), simulator.trace_hash(), network.stats()};
}

TEST(NetworkTest, TwoHostPingPongThroughTheSeams) {
  const PingPongResult result = RunPingPong(21);
  // Each round: 1 ms + latency ~0.05 ms + two one-way delays ~0.6 ms: ~600 rounds in 1 s.
  EXPECT_GT(result.rounds, 500);
  EXPECT_LT(result.rounds, 700);
  double sum_ms = 0.0;
  for (const TimeNs rtt : result.rtts_ns) {
    EXPECT_GT(rtt, 0);
    sum_ms += core::NsToMs(rtt);
  }
  // The mean RTT is two mean one-way delays (0.6 ms) on a clock 80 ppm fast; 600 samples of
  // std 0.14 ms give a standard error of 0.006 ms, bound 0.03 ms.
  EXPECT_NEAR(sum_ms / static_cast<double>(result.rtts_ns.size()), 0.6, 0.03);
  EXPECT_EQ(result.stats.delivered, result.stats.sent);
}

TEST(NetworkTest, DeterministicBySeed) {
  const PingPongResult first = RunPingPong(99);
  const PingPongResult again = RunPingPong(99);
  const PingPongResult other = RunPingPong(100);
  EXPECT_EQ(first.trace_hash, again.trace_hash);
  EXPECT_EQ(first.rtts_ns, again.rtts_ns);
  EXPECT_NE(first.trace_hash, other.trace_hash);
  EXPECT_NE(first.rtts_ns, other.rtts_ns);
}

TEST(NetworkTest, AddingAHostDoesNotShiftAnotherLinksNumbers) {
  // Random streams are named, so a third host with its own traffic leaves a -> b unchanged.
  auto delays = [](bool extra_host, std::uint64_t seed = 8) {
    Simulator simulator;
    Network network(simulator, seed);
    Host& a = network.AddHost("a", ClockConfig{});
    if (extra_host) network.AddHost("c", ClockConfig{}).OpenTransport(1).SendTo({"a", 1}, {});
    Host& b = network.AddHost("b", ClockConfig{});
    std::vector<TimeNs> times;
    b.OpenTransport(2).SetReceiveHandler(
        [&](const core::Datagram&) { times.push_back(simulator.now_ns()); });
    core::Transport& sender = a.OpenTransport(1);
    for (int i = 0; i < 50; ++i) sender.SendTo({"b", 2}, {});
    simulator.RunUntil(kNsPerS);
    return times;
  };
  const std::vector<TimeNs> alone = delays(false);
  // The comparison means something: all 50 arrived, at times that depend on the link's stream
  // (the default link has jitter), so a shared stream would have shifted them.
  ASSERT_EQ(alone.size(), 50u);
  EXPECT_NE(alone, delays(false, 9));
  EXPECT_EQ(alone, delays(true));
}

// The link's configuration problems, named as the scenario file names them.
TEST(NetworkTest, LinkConfigProblemsNameTheField) {
  LinkConfig link;
  EXPECT_TRUE(link.Problems().empty());
  link.delay_ms_mean = 0.0;  // with the default jitter of 0.05 ms
  ASSERT_EQ(link.Problems().size(), 1u);
  EXPECT_EQ(link.Problems()[0].field, "delay_ms_jitter");
  link.delay_ms_jitter = 0.0;
  link.loss_pct = 100.0;  // the bound
  EXPECT_TRUE(link.Problems().empty());
  link.queue_limit = 0;
  ASSERT_EQ(link.Problems().size(), 1u);
  EXPECT_EQ(link.Problems()[0].field, "queue_limit");
  EXPECT_THROW(link.Validate(), std::invalid_argument);
}

// receive_stamp_in_loop: a datagram arriving while the receiver's loop is busy waits for it and
// is stamped then (a user-space stamp); without it, the arrival is the stamp, busy or not.
TEST(NetworkTest, ABusyLoopDelaysAUserSpaceReceiveStamp) {
  for (const bool in_loop : {true, false}) {
    Simulator simulator;
    Network network(simulator, 1);
    network.SetDefaultLink(LinkConfig{.delay_ms_mean = 0.5, .delay_ms_jitter = 0.0});
    Host& a = network.AddHost("a", ClockConfig{});
    Host& b = network.AddHost("b", ClockConfig{.receive_stamp_in_loop = in_loop});
    core::Transport& from = a.OpenTransport(7000);
    core::Transport& to = b.OpenTransport(8000);
    std::vector<TimeNs> stamps;
    to.SetReceiveHandler([&](const core::Datagram& d) { stamps.push_back(d.receive_time_ns); });
    b.host_loop().CallAt(kNsPerMs, [&] { b.host_loop().BusyFor(4 * kNsPerMs); });  // 1-5 ms
    a.loop().CallAt(2 * kNsPerMs, [&] { from.SendTo({"b", 8000}, Bytes("x")); });  // at 2.5
    a.loop().CallAt(6 * kNsPerMs, [&] { from.SendTo({"b", 8000}, Bytes("y")); });  // at 6.5
    simulator.RunUntil(kNsPerS);
    ASSERT_EQ(stamps.size(), 2u);
    EXPECT_EQ(stamps[0], in_loop ? 5 * kNsPerMs : 2 * kNsPerMs + 500 * kNsPerUs) << in_loop;
    EXPECT_EQ(stamps[1], 6 * kNsPerMs + 500 * kNsPerUs) << in_loop;
    EXPECT_EQ(network.stats().delivered, 2u);
  }
}

}  // namespace
}  // namespace trigait::netsim
