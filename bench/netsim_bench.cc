// Event throughput of netsim: how many simulator events per second of wall time the
// discrete-event core, host timers and datagram links sustain.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "netsim/network.h"

namespace trigait::netsim {
namespace {

using core::kNsPerMs;
using core::kNsPerUs;

// The raw core: a chain of ScheduleAfter callbacks with 64 events pending at all times.
void BM_SimulatorChain(benchmark::State& state) {
  Simulator simulator;
  std::function<void()> step;
  step = [&] { simulator.ScheduleAfter(64, step); };
  for (int i = 0; i < 64; ++i) simulator.ScheduleAt(i, step);
  for (auto _ : state) simulator.RunFor(1000 * 64);
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(simulator.events_run()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatorChain);

// Two hosts with drifting clocks and wake-up latency, seen only through the seams: a's 1 ms
// timer sends a ping to b, b answers, a re-arms its timer on the pong. Per round: a timer
// wake-up and two datagram deliveries.
void BM_TimerPingPong(benchmark::State& state) {
  Simulator simulator;
  Network network(simulator, 1);
  network.SetDefaultLink(LinkConfig{.delay_ms_mean = 0.2, .delay_ms_jitter = 0.05});
  Host& a = network.AddHost("a", ClockConfig{.offset_ms = 3.0,
                                             .drift_ppm = 60.0,
                                             .wakeup_latency_us_mean = 90.0,
                                             .wakeup_latency_us_std = 50.0});
  Host& b = network.AddHost("b", ClockConfig{.offset_ms = -2.0, .drift_ppm = -30.0});
  core::EventLoop& loop_a = a.loop();
  core::Transport& socket_a = a.OpenTransport(1);
  core::Transport& socket_b = b.OpenTransport(2);
  const std::vector<std::uint8_t> payload(64, 0x5a);
  std::function<void()> ping = [&] { socket_a.SendTo({"b", 2}, payload); };
  socket_b.SetReceiveHandler(
      [&](const core::Datagram& datagram) { socket_b.SendTo(datagram.source, payload); });
  socket_a.SetReceiveHandler([&](const core::Datagram&) { loop_a.CallAfter(kNsPerMs, ping); });
  loop_a.CallAfter(kNsPerMs, ping);
  for (auto _ : state) simulator.RunFor(100 * kNsPerMs);
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(simulator.events_run()), benchmark::Counter::kIsRate);
  state.counters["rounds_per_s"] = benchmark::Counter(
      static_cast<double>(network.stats().delivered) / 2.0, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TimerPingPong);

// A 4-host rig-like load: 3 clients each send a 30 Hz frame and a 1 Hz sync probe to a
// server that answers probes; every host also runs a 1 ms housekeeping timer.
void BM_FourHostRig(benchmark::State& state) {
  Simulator simulator;
  Network network(simulator, 7);
  Host& server = network.AddHost(
      "server", ClockConfig{.wakeup_latency_us_mean = 50.0, .wakeup_latency_us_std = 30.0});
  core::Transport& server_socket = server.OpenTransport(9000);
  server_socket.SetReceiveHandler([&](const core::Datagram& datagram) {
    if (datagram.payload.size() == 48) server_socket.SendTo(datagram.source, datagram.payload);
  });
  std::vector<std::function<void()>> tasks;
  tasks.reserve(8);
  std::vector<Host*> hosts{&server};
  for (const char* name : {"k1", "k2", "k3"}) {
    Host& client = network.AddHost(name, ClockConfig{.offset_ms = 10.0,
                                                     .drift_ppm = 80.0,
                                                     .wakeup_latency_us_mean = 90.0,
                                                     .wakeup_latency_us_std = 60.0});
    hosts.push_back(&client);
    core::Transport& socket = client.OpenTransport(9001);
    socket.SetReceiveHandler([](const core::Datagram&) {});
    core::EventLoop& loop = client.loop();
    const std::vector<std::uint8_t> frame(1200, 1);
    const std::vector<std::uint8_t> probe(48, 2);
    std::function<void()>& send_frame = tasks.emplace_back();
    send_frame = [&loop, &socket, &send_frame, frame] {
      socket.SendTo({"server", 9000}, frame);
      loop.CallAfter(33'333'333, send_frame);
    };
    std::function<void()>& send_probe = tasks.emplace_back();
    send_probe = [&loop, &socket, &send_probe, probe] {
      socket.SendTo({"server", 9000}, probe);
      loop.CallAfter(1'000'000'000, send_probe);
    };
    loop.CallAfter(0, send_frame);
    loop.CallAfter(0, send_probe);
  }
  std::vector<std::function<void()>> housekeeping(hosts.size());
  for (std::size_t i = 0; i < hosts.size(); ++i) {
    core::EventLoop& loop = hosts[i]->loop();
    std::function<void()>& tick = housekeeping[i];
    tick = [&loop, &tick] { loop.CallAfter(kNsPerMs, tick); };
    loop.CallAfter(kNsPerMs, tick);
  }
  for (auto _ : state) simulator.RunFor(core::kNsPerS);
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(simulator.events_run()), benchmark::Counter::kIsRate);
  state.counters["sim_s_per_s"] =
      benchmark::Counter(core::NsToSeconds(simulator.now_ns()), benchmark::Counter::kIsRate);
  benchmark::DoNotOptimize(kNsPerUs);
}
BENCHMARK(BM_FourHostRig);

}  // namespace
}  // namespace trigait::netsim

BENCHMARK_MAIN();
