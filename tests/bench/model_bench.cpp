// Benchmarks of the lumped deployment model (issue: ≤ 1 ms for one 150 ms deployment of the
// calibrated case at the shipped tolerance, with the 5 kHz series). Counters report the solver
// work per deployment.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "model/case_file.h"
#include "model/simulation.h"

namespace {

ats::model::Case calibratedCase() {
  return ats::model::loadCase(std::string(ATS_CONFIG_DIR) + "/bag_a_ats.case.json");
}

void reportSolverWork(benchmark::State& state, const ats::model::Summary& s) {
  state.counters["steps"] = static_cast<double>(s.stats.steps);
  state.counters["rejected"] = static_cast<double>(s.stats.rejectedSteps);
  state.counters["rhs_evals"] = static_cast<double>(s.stats.rhsEvaluations);
  state.counters["peak_v_m_s"] = s.peakTargetVelocityMS;
  state.counters["closure"] = s.maxClosureRelativeError;
}

// The full product: time series at 5 kHz (751 samples) plus the summary.
void BM_CalibratedDeploymentWithSeries(benchmark::State& state) {
  const ats::model::Case c = calibratedCase();
  ats::model::Summary last;
  for (auto _ : state) {
    ats::model::SimulationResult r = ats::model::simulate(c);
    benchmark::DoNotOptimize(r.series.data());
    last = r.summary;
  }
  reportSolverWork(state, last);
}
BENCHMARK(BM_CalibratedDeploymentWithSeries)->Unit(benchmark::kMicrosecond);

// Summary only, as in calibration and fitting loops.
void BM_CalibratedDeploymentSummary(benchmark::State& state) {
  const ats::model::Case c = calibratedCase();
  ats::model::Summary last;
  for (auto _ : state) {
    last = ats::model::simulateSummary(c);
    benchmark::DoNotOptimize(&last);
  }
  reportSolverWork(state, last);
}
BENCHMARK(BM_CalibratedDeploymentSummary)->Unit(benchmark::kMicrosecond);

// The same deployment at looser and tighter tolerances, to show the cost of accuracy.
void BM_CalibratedDeploymentAtTolerance(benchmark::State& state) {
  ats::model::Case c = calibratedCase();
  c.sim.relativeTolerance = std::pow(10.0, -static_cast<double>(state.range(0)));
  ats::model::Summary last;
  for (auto _ : state) {
    last = ats::model::simulateSummary(c);
    benchmark::DoNotOptimize(&last);
  }
  reportSolverWork(state, last);
}
BENCHMARK(BM_CalibratedDeploymentAtTolerance)->DenseRange(5, 9, 1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
