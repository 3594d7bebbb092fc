// The rig's per-datagram costs: encoding, decoding, and the authentication's seal and open
// (rig/datagram_auth.h: HMAC-SHA-512-256), on a measurement of the six gait joints (270 bytes,
// what a client sends each cycle) and an NTP request (48 bytes).
#include <benchmark/benchmark.h>

#include "rig/datagram_auth.h"
#include "rig/wire_format.h"

namespace {

using namespace trigait;

std::vector<std::uint8_t> GaitMeasurement() {
  rig::MeasurementMessage message;
  message.sensor_index = 1;
  message.cycle = 123456;
  message.capture_time_ns = 1'700'000'000'000'000'000;
  message.send_time_ns = message.capture_time_ns + 1'000'000;
  for (const core::JointId joint : core::kGaitJoints) {
    rig::WireJoint wire;
    wire.joint = joint;
    wire.state = core::TrackingState::kTracked;
    wire.depth_m = 2.5;
    wire.theta1_rad = 0.1;
    wire.theta2_rad = -0.2;
    wire.tracker_depth_m = 2.51;
    message.joints.push_back(wire);
  }
  return rig::Encode(message);
}

rig::RigKey BenchKey() {
  rig::RigKey key;
  key.bytes.fill(0x42);
  return key;
}

void BM_EncodeMeasurement(benchmark::State& state) {
  rig::MeasurementMessage message;
  const auto bytes = GaitMeasurement();
  message = std::get<rig::MeasurementMessage>(rig::Decode(bytes).message());
  for (auto _ : state) benchmark::DoNotOptimize(rig::Encode(message));
}
BENCHMARK(BM_EncodeMeasurement);

void BM_DecodeMeasurement(benchmark::State& state) {
  const auto bytes = GaitMeasurement();
  for (auto _ : state) benchmark::DoNotOptimize(rig::Decode(bytes));
}
BENCHMARK(BM_DecodeMeasurement);

void BM_SealMeasurement(benchmark::State& state) {
  const rig::DatagramAuth auth(BenchKey());
  const auto bytes = GaitMeasurement();
  std::uint64_t sequence = 1;
  for (auto _ : state) benchmark::DoNotOptimize(auth.Seal(bytes, 1, sequence++));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
BENCHMARK(BM_SealMeasurement);

void BM_OpenMeasurement(benchmark::State& state) {
  const rig::DatagramAuth auth(BenchKey());
  const auto sealed = auth.Seal(GaitMeasurement(), 1, 7);
  for (auto _ : state) benchmark::DoNotOptimize(auth.Open(sealed));
}
BENCHMARK(BM_OpenMeasurement);

void BM_OpenForgedMeasurement(benchmark::State& state) {
  // What a flood of forgeries costs the server per datagram.
  const rig::DatagramAuth auth(BenchKey());
  auto forged = auth.Seal(GaitMeasurement(), 1, 7);
  forged.back() ^= 1;
  for (auto _ : state) benchmark::DoNotOptimize(auth.Open(forged));
}
BENCHMARK(BM_OpenForgedMeasurement);

void BM_SealNtpRequest(benchmark::State& state) {
  const rig::DatagramAuth auth(BenchKey());
  const auto ntp = rig::EncodeNtp(rig::NtpClientRequest(1'700'000'000'000'000'000, 0));
  std::uint64_t sequence = 1;
  for (auto _ : state) benchmark::DoNotOptimize(auth.Seal(ntp, 1, sequence++));
}
BENCHMARK(BM_SealNtpRequest);

void BM_ReplayWindowInOrder(benchmark::State& state) {
  rig::ReplayWindow window;
  std::uint64_t sequence = 1;
  for (auto _ : state) benchmark::DoNotOptimize(window.Accept(sequence++));
}
BENCHMARK(BM_ReplayWindowInOrder);

}  // namespace

BENCHMARK_MAIN();
