// Benchmarks of the analysis hot paths (issue 5 targets), one BM_ function per target:
//   BM_CfcFilterAndIntegration: CFC 180 + trapezoidal integration of 1 M samples at 5 kHz ≤ 5 ms.
// Run by hand: ./build/tests/bench/analysis_bench
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "analysis/cfc_filter.h"
#include "analysis/signal.h"

namespace {

/// Keeps freed memory in the process (glibc otherwise returns blocks of megabytes to the kernel
/// at once and faults them in again on the next allocation), so a benchmark of a function that
/// returns a new multi-megabyte vector measures the function, not first-touch page faults; a
/// long-running analysis process is in this state after its first shot. In the development
/// sandbox first-touching 8 MB costs ≈ 20 ms (≈ 10 µs a page; bare metal: well under 1 µs). The
/// warm = 0 case measures with them (it runs first: once set, the allocator keeps its memory for
/// the rest of the process).
void keepFreedMemory() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

/// An accelerometer-like record: a few tones and seeded noise, `n` samples at `rateHz`.
std::vector<double> accelerationRecord(std::size_t n, double rateHz) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 1);
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / rateHz;
    x[k] = 300 * std::sin(2 * 3.14159265358979 * 40 * t) +
           20 * std::sin(2 * 3.14159265358979 * 1500 * t) + noise(rng);
  }
  return x;
}

// The acceleration path of analyzeShot: filter at CFC 180 (J211), then integrate to velocity.
// Argument 0: samples; argument 1: 1 = warm allocator (the figure), 0 = as the allocator comes.
void BM_CfcFilterAndIntegration(benchmark::State& state) {
  if (state.range(1) == 1)
    keepFreedMemory();
  const double rate = 5000;
  const auto n = static_cast<std::size_t>(state.range(0));
  const std::vector<double> a = accelerationRecord(n, rate);
  for (auto _ : state) {
    const std::vector<double> filtered =
        ats::analysis::cfcFilter(a, 180, rate, ats::analysis::CfcVariant::SaeJ211);
    const std::vector<double> v = ats::analysis::integrateTrapezoid(filtered, 1 / rate, 0);
    benchmark::DoNotOptimize(v.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(n));
}
BENCHMARK(BM_CfcFilterAndIntegration)
    ->Args({1000000, 0})  // first: keepFreedMemory() lasts for the process
    ->Args({1000000, 1})
    ->ArgNames({"samples", "warm"})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

// BM_FiveParameterFit: Levenberg–Marquardt over ξ, θ, a₀, C_D and A_leak against simulated shots
// (one shot, as `ats fit RUN --params xi,theta,a0,cd,leak`; and two) ≤ 2 s. The shots — the
// simulated rig with a perturbed Bag A, spread 0, through the DAQ pipeline — are made and
// analysed once, outside the timing; each iteration is a whole fit from the shipped Bag A,
// including the ratings before and after and the standard errors.
#include "analysis/prediction.h"
#include "tests/analysis/simulated_shot.h"

namespace {

void BM_FiveParameterFit(benchmark::State& state) {
  using namespace ats;
  const model::Case base = test::shippedCase("bag_a_ats.case.json");
  std::vector<model::Case> cases;
  std::vector<analysis::ShotAnalysis> shots;
  for (std::int64_t s = 0; s < state.range(0); ++s) {
    const analysis::ShotData data = test::simulatedShot(
        static_cast<std::uint64_t>(31 + s), 0.0, [s](hw_sim::SimSettings& settings) {
          model::BagParams& bag = settings.rig.nominal.bag;
          bag.areaVolumeFraction *= 1.12;
          bag.a0OverA *= 0.9;
          bag.dischargeChoked *= 0.95;
          bag.dischargeUnchoked *= 0.95;
          bag.leakAreaM2 *= 1.2;
          settings.rig.nominal.reservoir.pressureGaugePa *= 1.0 + 0.33 * static_cast<double>(s);
        });
    shots.push_back(analysis::analyzeShot(data));
    cases.push_back(analysis::caseForShot(base, nlohmann::json::object(),
                                          shots.back().metrics.reservoirPressureAtT0Pa));
  }
  analysis::FitOptions options;
  options.parameters = {{"xi", base.bag.areaVolumeFraction, 0.1, 0.6},
                        {"theta", base.bag.contactVolumeFraction, 0.1, 0.5},
                        {"a0", base.bag.a0OverA, 0.0, 0.5},
                        {"cd", base.bag.dischargeChoked, 0.4, 1.0},
                        {"leak", base.bag.leakAreaM2, 0.0002, 0.005}};
  analysis::FitResult result;
  for (auto _ : state) {
    result = analysis::fitShots(cases, shots, options);
    benchmark::DoNotOptimize(result.values.data());
  }
  state.counters["iterations"] = result.iterations;
  state.counters["model_runs"] = result.modelRuns;
}
BENCHMARK(BM_FiveParameterFit)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

// BM_Iso18571TwoCurves: ISO/TS 18571 rating of two 5 000-sample curves (0.5 s at the standard's
// 10 kHz) ≤ 20 ms: a deceleration pulse, and a model of it 3 % larger, 2.5 ms late and with a
// decaying 180 Hz ringing the test lacks (phase search over ±1000 lags, banded DTW of radius
// ≈ 500, slope), as one `rateIso18571` call.
#include <algorithm>

#include "analysis/iso18571.h"

namespace {

double decelerationPulse(double tS) {
  constexpr double kPi = 3.14159265358979;
  return tS <= 0.0 ? 0.0 : 300.0 * std::sin(kPi * std::min(tS, 0.08) / 0.08) * std::exp(-8.0 * tS);
}

void BM_Iso18571TwoCurves(benchmark::State& state) {
  constexpr double kPi = 3.14159265358979;
  constexpr std::size_t kSamples = 5000;
  std::vector<double> reference(kSamples), comparison(kSamples);
  for (std::size_t i = 0; i < kSamples; ++i) {
    const double t = static_cast<double>(i) * 1e-4;
    reference[i] = decelerationPulse(t - 0.05);
    comparison[i] = 1.03 * decelerationPulse(t - 0.0525) +
                    4.0 * std::sin(2 * kPi * 180.0 * t) * std::exp(-5.0 * t);
  }
  double total = 0;
  int shift = 0;
  for (auto _ : state) {
    const ats::analysis::Iso18571Rating rating = ats::analysis::rateIso18571(reference, comparison);
    // The address, not DoNotOptimize(rating.total): benchmark 1.7.1's read-write "+m,r" form
    // for a non-const lvalue is miscompiled by GCC 12 here (total read back as a stale register).
    benchmark::DoNotOptimize(&rating);
    total = rating.total;
    shift = rating.phaseShiftSamples;
  }
  state.counters["R"] = total;
  state.counters["shift"] = shift;
}
BENCHMARK(BM_Iso18571TwoCurves)->Unit(benchmark::kMillisecond);

}  // namespace
