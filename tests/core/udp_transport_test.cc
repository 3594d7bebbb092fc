#include "core/os/udp_transport.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace trigait::core::os {
namespace {

const Endpoint kLoopbackAny{"127.0.0.1", 0};

// Fails the test and stops the loop if it runs longer than `limit_ns` (no test should hang).
void AddWatchdog(PollEventLoop& loop, TimeNs limit_ns) {
  loop.CallAfter(limit_ns, [&loop] {
    ADD_FAILURE() << "watchdog: the loop ran too long";
    loop.Stop();
  });
}

std::vector<std::uint8_t> Bytes(const std::string& text) {
  return std::vector<std::uint8_t>(text.begin(), text.end());
}

TEST(UdpTransportTest, BindsEphemeralPortAndReportsIt) {
  PollEventLoop loop;
  UdpTransport transport(loop, kLoopbackAny);
  EXPECT_EQ(transport.local_endpoint().host, "127.0.0.1");
  EXPECT_NE(transport.local_endpoint().port, 0);
  const auto opened = UdpTransport::Open(loop, Endpoint{"localhost", 0});
  EXPECT_EQ(opened->local_endpoint().host, "127.0.0.1");
  EXPECT_NE(opened->local_endpoint().port, transport.local_endpoint().port);
}

TEST(UdpTransportTest, LoopbackRoundTripWithPlausibleReceiveTimes) {
  PollEventLoop loop;
  UdpTransport a(loop, kLoopbackAny);
  UdpTransport b(loop, kLoopbackAny);
  std::vector<Datagram> at_a, at_b;
  std::vector<TimeNs> clock_at_handler;
  b.SetReceiveHandler([&](const Datagram& d) {
    at_b.push_back(d);
    clock_at_handler.push_back(loop.clock().NowNs());
    EXPECT_TRUE(b.SendTo(d.source, Bytes("pong")));
  });
  a.SetReceiveHandler([&](const Datagram& d) {
    at_a.push_back(d);
    clock_at_handler.push_back(loop.clock().NowNs());
    loop.Stop();
  });
  AddWatchdog(loop, 2 * kNsPerS);
  const TimeNs sent_at = loop.clock().NowNs();
  ASSERT_TRUE(a.SendTo(b.local_endpoint(), Bytes("ping")));
  loop.Run();

  ASSERT_EQ(at_b.size(), 1u);
  ASSERT_EQ(at_a.size(), 1u);
  EXPECT_EQ(at_b[0].payload, Bytes("ping"));
  EXPECT_EQ(at_b[0].source, a.local_endpoint());
  EXPECT_EQ(at_a[0].payload, Bytes("pong"));
  EXPECT_EQ(at_a[0].source, b.local_endpoint());
  // Receive times: after the send (1 ms allowance for the realtime-to-steady conversion), not
  // after the handler ran, and within 1 s of the clock (the same clock domain; a loaded CI
  // machine may delay the handler by tens of ms).
  const Datagram* received[] = {&at_b[0], &at_a[0]};
  for (int i = 0; i < 2; ++i) {
    const TimeNs t = received[i]->receive_time_ns;
    EXPECT_GE(t, sent_at - kNsPerMs);
    EXPECT_LE(t, clock_at_handler[static_cast<std::size_t>(i)] + kNsPerMs);
    EXPECT_LT(clock_at_handler[static_cast<std::size_t>(i)] - t, kNsPerS);
  }
  EXPECT_EQ(a.counters().datagrams_sent, 1u);
  EXPECT_EQ(a.counters().datagrams_received, 1u);
  EXPECT_EQ(b.counters().bytes_received, 4u);
  // Linux gives SO_TIMESTAMPNS stamps on loopback.
  EXPECT_EQ(a.counters().kernel_timestamps + b.counters().kernel_timestamps, 2u);
}

TEST(UdpTransportTest, ReceiveTimesAreOnASkewedLoopClock) {
  // A loop clock one hour ahead and 200 ppm fast: times must be on it, not on the raw clock.
  PollEventLoop loop(SteadyClock(3600 * kNsPerS, 200.0));
  UdpTransport a(loop, kLoopbackAny);
  UdpTransport b(loop, kLoopbackAny);
  TimeNs received_at = 0, handler_at = 0;
  b.SetReceiveHandler([&](const Datagram& d) {
    received_at = d.receive_time_ns;
    handler_at = loop.clock().NowNs();
    loop.Stop();
  });
  AddWatchdog(loop, 2 * kNsPerS);
  ASSERT_TRUE(a.SendTo(b.local_endpoint(), Bytes("x")));
  loop.Run();
  EXPECT_LE(received_at, handler_at + kNsPerMs);
  EXPECT_LT(handler_at - received_at, kNsPerS);
}

TEST(UdpTransportTest, DrainsManyDatagramsAndLargestPayloadArrivesWhole) {
  PollEventLoop loop;
  UdpTransport a(loop, kLoopbackAny);
  // 1 MB of receive buffer: 301 datagrams sent before the loop runs must all fit.
  UdpTransport b(loop, kLoopbackAny, 1 << 20);
  ASSERT_GE(b.receive_buffer_bytes(), 1 << 20);
  std::vector<std::size_t> sizes;
  const int count = 300;  // More than kMaxDatagramsPerWakeUp: needs a second wake-up.
  b.SetReceiveHandler([&](const Datagram& d) {
    sizes.push_back(d.payload.size());
    if (sizes.size() == count + 1) loop.Stop();
  });
  AddWatchdog(loop, 2 * kNsPerS);
  for (int i = 0; i < count; ++i) {
    ASSERT_TRUE(a.SendTo(b.local_endpoint(), Bytes("datagram " + std::to_string(i))));
  }
  const std::vector<std::uint8_t> largest(Transport::kMaxPayloadBytes, 0xab);
  ASSERT_TRUE(a.SendTo(b.local_endpoint(), largest));
  loop.Run();
  ASSERT_EQ(sizes.size(), static_cast<std::size_t>(count + 1))
      << "sent " << a.counters().datagrams_sent << " send errors " << a.counters().send_errors
      << " received " << b.counters().datagrams_received << " receive errors "
      << b.counters().receive_errors << " kernel overflow drops "
      << b.counters().kernel_overflow_drops;
  EXPECT_EQ(sizes.back(), Transport::kMaxPayloadBytes);
}

TEST(UdpTransportTest, KernelBufferOverflowIsCounted) {
  PollEventLoop loop;
  UdpTransport a(loop, kLoopbackAny);
  // The smallest receive buffer the kernel allows (it rounds up to a few KB).
  UdpTransport b(loop, kLoopbackAny, 1);
  int received = 0;
  b.SetReceiveHandler([&](const Datagram&) { ++received; });
  const std::vector<std::uint8_t> payload(1000, 7);
  for (int i = 0; i < 200; ++i) ASSERT_TRUE(a.SendTo(b.local_endpoint(), payload));
  // Then one more after the loop has drained the buffer, to carry the final drop count.
  loop.CallAfter(10 * kNsPerMs, [&] { a.SendTo(b.local_endpoint(), payload); });
  loop.RunUntil(loop.clock().NowNs() + 30 * kNsPerMs);
  EXPECT_GT(received, 0);
  EXPECT_LT(received, 201);
  EXPECT_EQ(static_cast<std::uint64_t>(received) + b.counters().kernel_overflow_drops, 201u);
}

TEST(UdpTransportTest, OversizedAndBadDestinationSendsAreRejected) {
  PollEventLoop loop;
  UdpTransport a(loop, kLoopbackAny);
  const std::vector<std::uint8_t> too_big(Transport::kMaxPayloadBytes + 1, 0);
  EXPECT_FALSE(a.SendTo(a.local_endpoint(), too_big));
  EXPECT_EQ(a.counters().sends_rejected_too_large, 1u);
  EXPECT_FALSE(a.SendTo(Endpoint{"server.example", 9000}, Bytes("x")));
  EXPECT_FALSE(a.SendTo(Endpoint{"127.0.0.1", 0}, Bytes("x")));
  EXPECT_EQ(a.counters().sends_rejected_bad_destination, 2u);
  EXPECT_EQ(a.counters().datagrams_sent, 0u);
}

TEST(UdpTransportTest, TruncatedDatagramsAreDroppedAndCounted) {
  PollEventLoop loop;
  UdpTransport a(loop, kLoopbackAny);
  UdpTransport b(loop, kLoopbackAny);
  std::vector<std::vector<std::uint8_t>> got;
  b.SetReceiveHandler([&](const Datagram& d) {
    got.push_back(d.payload);
    loop.Stop();
  });
  // A plain socket sends more than kMaxPayloadBytes (UdpTransport itself refuses to).
  const int raw = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(raw, 0);
  sockaddr_in to;
  std::memset(&to, 0, sizeof(to));
  to.sin_family = AF_INET;
  to.sin_port = htons(b.local_endpoint().port);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const std::vector<std::uint8_t> big(Transport::kMaxPayloadBytes + 100, 1);
  ASSERT_EQ(
      sendto(raw, big.data(), big.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to)),
      static_cast<ssize_t>(big.size()));
  close(raw);
  ASSERT_TRUE(a.SendTo(b.local_endpoint(), Bytes("after")));
  AddWatchdog(loop, 2 * kNsPerS);
  loop.Run();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], Bytes("after"));
  EXPECT_EQ(b.counters().truncated_dropped, 1u);
  EXPECT_EQ(b.counters().datagrams_received, 1u);
}

TEST(UdpTransportTest, DatagramsWithoutHandlerAreCounted) {
  PollEventLoop loop;
  UdpTransport a(loop, kLoopbackAny);
  UdpTransport b(loop, kLoopbackAny);
  ASSERT_TRUE(a.SendTo(b.local_endpoint(), Bytes("nobody listens")));
  // Give the loop a moment of real time to pick the datagram up.
  loop.RunUntil(loop.clock().NowNs() + 20 * kNsPerMs);
  EXPECT_EQ(b.counters().received_without_handler, 1u);
}

TEST(UdpTransportTest, BindFailuresThrowNamingTheAddress) {
  PollEventLoop loop;
  UdpTransport first(loop, kLoopbackAny);
  const Endpoint taken = first.local_endpoint();
  try {
    UdpTransport second(loop, taken);
    FAIL() << "binding a taken port must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(taken.ToString()), std::string::npos) << e.what();
  }
  try {
    UdpTransport bad(loop, Endpoint{"not-an-address", 9000});
    FAIL() << "a host that is not IPv4 must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not-an-address:9000"), std::string::npos) << e.what();
  }
  // An address of no local interface (TEST-NET-1, RFC 5737).
  EXPECT_THROW(UdpTransport(loop, Endpoint{"192.0.2.1", 9000}), std::runtime_error);
  // A failed construction leaves no watch behind.
  EXPECT_EQ(loop.watched_fd_count(), 1u);
}

TEST(UdpTransportTest, DestructionUnregistersFromTheLoop) {
  PollEventLoop loop;
  {
    UdpTransport t(loop, kLoopbackAny);
    EXPECT_EQ(loop.watched_fd_count(), 1u);
  }
  EXPECT_EQ(loop.watched_fd_count(), 0u);
  loop.Run();  // Nothing left: returns at once.
}

}  // namespace
}  // namespace trigait::core::os
