#include "core/os/udp_transport.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace trigait::core::os {
namespace {

const Endpoint kLoopbackAny{"127.0.0.1", 0};

// Every test waits for the event it expects, never for a fixed window of real time, and
// bounds receive times by clock reads taken before and after them, never by a duration: a
// loaded machine may delay this thread by any amount. Only the watchdog is in real time, and
// generous: it fails a test whose event did not come at all, not one that came late.
constexpr TimeNs kWatchdogNs = 10 * kNsPerS;

// Fails the test and stops the loop if it runs longer than kWatchdogNs (no test should hang).
void AddWatchdog(PollEventLoop& loop) {
  loop.CallAfter(kWatchdogNs, [&loop] {
    ADD_FAILURE() << "watchdog: the loop ran too long";
    loop.Stop();
  });
}

// Runs the loop until `done()` holds (checked after every round of at most 1 ms); fails the
// test if that takes longer than kWatchdogNs. For events no callback of the test sees.
void RunUntilTrue(PollEventLoop& loop, const std::function<bool()>& done) {
  const TimeNs give_up_ns = loop.clock().NowNs() + kWatchdogNs;
  while (!done()) {
    if (loop.clock().NowNs() >= give_up_ns) {
      ADD_FAILURE() << "watchdog: the awaited event did not happen";
      return;
    }
    loop.RunUntil(loop.clock().NowNs() + kNsPerMs);
  }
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
  AddWatchdog(loop);
  const TimeNs sent_at = loop.clock().NowNs();
  ASSERT_TRUE(a.SendTo(b.local_endpoint(), Bytes("ping")));
  loop.Run();

  ASSERT_EQ(at_b.size(), 1u);
  ASSERT_EQ(at_a.size(), 1u);
  EXPECT_EQ(at_b[0].payload, Bytes("ping"));
  EXPECT_EQ(at_b[0].source, a.local_endpoint());
  EXPECT_EQ(at_a[0].payload, Bytes("pong"));
  EXPECT_EQ(at_a[0].source, b.local_endpoint());
  // Receive times on the loop's clock, between clock reads that bracket each arrival: after
  // its send (the ping's before SendTo, the pong's in b's handler before it replied) and not
  // after its handler ran; 1 ms allowance for the realtime-to-steady conversion. (A stamp in
  // another clock domain is off by hours or decades; no bound on the delay, which load sets.)
  const TimeNs sent_after_ns[] = {sent_at, clock_at_handler[0]};
  const Datagram* received[] = {&at_b[0], &at_a[0]};
  for (int i = 0; i < 2; ++i) {
    const TimeNs t = received[i]->receive_time_ns;
    EXPECT_GE(t, sent_after_ns[i] - kNsPerMs) << i;
    EXPECT_LE(t, clock_at_handler[static_cast<std::size_t>(i)] + kNsPerMs) << i;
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
  AddWatchdog(loop);
  const TimeNs sent_at = loop.clock().NowNs();
  ASSERT_TRUE(a.SendTo(b.local_endpoint(), Bytes("x")));
  loop.Run();
  // Between the send and the handler on the skewed clock (the raw one is an hour behind).
  EXPECT_GE(received_at, sent_at - kNsPerMs);
  EXPECT_LE(received_at, handler_at + kNsPerMs);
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
  AddWatchdog(loop);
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
  const std::vector<std::uint8_t> payload(1000, 7);
  // Then one more, told apart by its content, once the loop has drained the buffer: it carries
  // the final drop count (SO_RXQ_OVFL is as of the datagram read). The first reception adds
  // the timer that sends it: a handler runs inside the drain of the socket, and a timer added
  // by it fires after the drain, whenever that is (a send fixed at +10 ms, and a window of
  // 30 ms, failed when the thread was delayed).
  const std::vector<std::uint8_t> last(1000, 8);
  int received = 0;
  bool last_sent = false;
  bool last_received = false;
  b.SetReceiveHandler([&](const Datagram& d) {
    ++received;
    if (d.payload == last) {
      last_received = true;
      loop.Stop();
    } else if (!last_sent) {
      last_sent = true;
      loop.CallAfter(0, [&] { EXPECT_TRUE(a.SendTo(b.local_endpoint(), last)); });
    }
  });
  for (int i = 0; i < 200; ++i) ASSERT_TRUE(a.SendTo(b.local_endpoint(), payload));
  AddWatchdog(loop);
  loop.Run();
  ASSERT_TRUE(last_received);
  EXPECT_GT(received, 1);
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
  AddWatchdog(loop);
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
  // Until b has read it (a fixed 20 ms window ended before the loop polled when the thread
  // was delayed); then it must have been counted as having no handler.
  RunUntilTrue(loop, [&] { return b.counters().datagrams_received == 1; });
  EXPECT_EQ(b.counters().datagrams_received, 1u);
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
