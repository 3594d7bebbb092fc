// Fusion speed on one core: joint fusions per second of each method (issue 7's targets:
// multiview at least 1 M/s, the paper's trilateration at least 10 M/s); multiview also with
// five views, and filtered (three view updates of the tracking filter and its answer, per joint
// and cycle). Inputs are a ring of
// precomputed noisy measurements of paper_walk's rig, so the loop measures the math alone.
// Run: build/fusion_bench
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <vector>

#include "core/random.h"
#include "fusion/least_squares.h"
#include "fusion/multiview.h"
#include "fusion/tracking_filter.h"
#include "fusion/trilateration.h"

namespace {

using trigait::fusion::RangeObservation;
using trigait::fusion::View;

constexpr std::size_t kRing = 1024;  // distinct inputs, cycled

// paper_walk's sensors and points along its walking line, 0.1-1 m high.
const std::array<Eigen::Vector3d, 3> kSensors = {
    Eigen::Vector3d(0.0, 0.0, 2.2), Eigen::Vector3d(3.6, 0.0, 2.2), Eigen::Vector3d(1.8, 4.6, 2.2)};
Eigen::Vector3d PointNumber(trigait::core::Rng& rng) {
  return {rng.Uniform(0.3, 3.3), rng.Uniform(1.8, 2.2), rng.Uniform(0.1, 1.0)};
}

// The benchmark's rate: one fusion per iteration.
void ReportFusionsPerSecond(benchmark::State& state) {
  state.counters["fusions/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// A ring of N noisy views (20 mm per axis) of points on the walking line from `sensors`.
template <std::size_t N>
std::vector<std::array<View, N>> ViewRing(std::uint64_t seed,
                                          const std::array<Eigen::Vector3d, N>& sensors) {
  trigait::core::Rng rng(seed);
  std::vector<std::array<View, N>> inputs(kRing);
  for (auto& views : inputs) {
    const Eigen::Vector3d truth = PointNumber(rng);
    for (std::size_t i = 0; i < N; ++i) {
      views[i] = View{truth + Eigen::Vector3d(rng.Normal(0.0, 0.02), rng.Normal(0.0, 0.02),
                                              rng.Normal(0.0, 0.02)),
                      sensors[i], 0.02, 0.04};
    }
  }
  return inputs;
}

// FuseViews over a ring of view sets, one per iteration.
template <typename Inputs>
void FuseTheRing(benchmark::State& state, const Inputs& inputs) {
  std::size_t k = 0;
  for (auto _ : state) {
    auto fix = trigait::fusion::FuseViews(inputs[k++ % kRing]);
    benchmark::DoNotOptimize(fix);
  }
  ReportFusionsPerSecond(state);
}

void BM_Multiview(benchmark::State& state) { FuseTheRing(state, ViewRing(1, kSensors)); }
BENCHMARK(BM_Multiview);

// Five views: rig5_walk's two more sensors.
void BM_Multiview5(benchmark::State& state) {
  const std::array<Eigen::Vector3d, 5> sensors = {kSensors[0], kSensors[1], kSensors[2],
                                                  Eigen::Vector3d(-0.4, 3.0, 2.2),
                                                  Eigen::Vector3d(4.0, 3.0, 2.2)};
  FuseTheRing(state, ViewRing(4, sensors));
}
BENCHMARK(BM_Multiview5);

// filtered: per joint and 60 ms cycle, the three views (frames 11 ms apart) update the filter
// in time order and it answers at their mean time; a point walking at 1.3 m/s.
void BM_Filtered(benchmark::State& state) {
  trigait::core::Rng rng(5);
  std::vector<Eigen::Vector3d> noise(kRing * 3);
  for (auto& n : noise)
    n = Eigen::Vector3d(rng.Normal(0, 0.03), rng.Normal(0, 0.03), rng.Normal(0, 0.03));
  const Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity() * 0.03 * 0.03;
  trigait::fusion::TrackingFilter filter;
  double time_s = 0.0;
  std::size_t k = 0;
  for (auto _ : state) {
    for (int view = 0; view < 3; ++view) {
      const double t = time_s + 0.011 * view;
      const Eigen::Vector3d p(0.3 + std::fmod(1.3 * t, 3.0), 2.0, 0.9);
      benchmark::DoNotOptimize(filter.Update(t, p + noise[k++ % noise.size()], covariance));
    }
    benchmark::DoNotOptimize(filter.PositionAt(time_s + 0.011));
    time_s += 0.06;
  }
  ReportFusionsPerSecond(state);
}
BENCHMARK(BM_Filtered);

void BM_LeastSquares(benchmark::State& state) {
  trigait::core::Rng rng(2);
  std::vector<std::array<RangeObservation, 3>> inputs(kRing);
  std::vector<Eigen::Vector3d> starts(kRing);
  for (std::size_t r = 0; r < kRing; ++r) {
    const Eigen::Vector3d truth = PointNumber(rng);
    for (std::size_t i = 0; i < 3; ++i) {
      inputs[r][i] = {kSensors[i], (truth - kSensors[i]).norm() + rng.Normal(0.0, 0.01), 0.01};
    }
    starts[r] = truth + Eigen::Vector3d(0.05, -0.05, 0.05);  // e.g. the previous estimate
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t r = k++ % kRing;
    auto fix = trigait::fusion::LeastSquaresRanges(inputs[r], starts[r]);
    benchmark::DoNotOptimize(fix);
  }
  ReportFusionsPerSecond(state);
}
BENCHMARK(BM_LeastSquares);

// single_<sensor> and tracker_<sensor>: the paper's Eq. 8 in its general form, one reading.
void BM_SingleSensor(benchmark::State& state) {
  trigait::core::Rng rng(6);
  Eigen::Matrix3d R_WC;
  R_WC << 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0;  // looking along +x, level
  std::vector<trigait::fusion::SensorReading> inputs(kRing);
  for (auto& reading : inputs) {
    reading = {rng.Uniform(2.0, 4.0), rng.Uniform(-0.5, 0.5), rng.Uniform(-0.4, 0.4)};
  }
  std::size_t k = 0;
  for (auto _ : state) {
    auto p = trigait::fusion::SingleSensorPosition(inputs[k++ % kRing], R_WC, kSensors[0]);
    benchmark::DoNotOptimize(p);
  }
  ReportFusionsPerSecond(state);
}
BENCHMARK(BM_SingleSensor);

void BM_Trilateration(benchmark::State& state) {
  trigait::core::Rng rng(3);
  const auto frame = trigait::fusion::MakeTrilaterationFrame((kSensors[1] - kSensors[0]).norm(),
                                                             (kSensors[2] - kSensors[0]).norm(),
                                                             (kSensors[2] - kSensors[1]).norm());
  std::vector<std::array<double, 3>> inputs(kRing);
  for (auto& ranges : inputs) {
    const Eigen::Vector3d truth = PointNumber(rng);
    for (std::size_t i = 0; i < 3; ++i) {
      ranges[i] = (truth - kSensors[i]).norm() + rng.Normal(0.0, 0.005);
    }
  }
  std::size_t k = 0;
  for (auto _ : state) {
    auto p = trigait::fusion::TrilaterateRanges(frame.value(), inputs[k++ % kRing],
                                                trigait::fusion::PlaneSide::kNegativeZ);
    benchmark::DoNotOptimize(p);
  }
  ReportFusionsPerSecond(state);
}
BENCHMARK(BM_Trilateration);

}  // namespace

BENCHMARK_MAIN();
