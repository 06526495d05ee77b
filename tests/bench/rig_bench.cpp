// Benchmark of the end of a shot (issue target ≤ 1 s): from the end of the acquisition to
// everything stored and analysed, for the 0.6 s record of config/sim.rig.json (0.1 s pre-trigger
// + 0.5 s post-trigger at 5 kHz, 4 channels):
//   BM_EndOfShot: RunStore::finalize (raw counts, events, counters) + rig::computeProducts
//   (analysis, model prediction, ISO 18571) + rig::storeProducts + rig::writeReport.
// Run by hand: ./build/tests/bench/rig_bench
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "db/database.h"
#include "db/run_store.h"
#include "rig/shot_products.h"
#include "tests/support/cases.h"
#include "tests/support/simulated_run.h"

namespace {

namespace fs = std::filesystem;
using namespace ats;

void BM_EndOfShot(benchmark::State& state) {
  // The shot, acquired once through the simulated rig's real pipeline.
  static const db::RunRecord record = test::simulatedRun(1);
  const model::Case shotCase = test::shippedCase("bag_a_ats.case.json");
  const fs::path dir = fs::temp_directory_path() / ("ats_rig_bench_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    db::Database database = db::Database::open((dir / "runs.sqlite").string());
    db::RunStore store(database);
    std::vector<db::ChannelRecord> channels = record.channels;
    for (auto& c : channels)
      c.raw.clear();  // begun as a shot begins: names and scaling, no samples yet

    std::size_t reportBytes = 0;
    bool complete = true;
    for (auto _ : state) {
      state.PauseTiming();
      db::RunRecord run = record;
      run.id = store.beginRun(run.header, channels);
      const std::string report = (dir / ("run-" + std::to_string(run.id) + ".html")).string();
      state.ResumeTiming();

      store.finalize(run);
      const rig::ShotProducts products = rig::computeProducts(run, shotCase);
      rig::storeProducts(store, run.id, products);
      rig::writeReport(run, products, report);

      state.PauseTiming();
      complete = complete && products.analysis && products.prediction;
      reportBytes = fs::file_size(report);
      benchmark::DoNotOptimize(&products);
      state.ResumeTiming();
    }
    if (!complete)
      state.SkipWithError("the simulated shot was not analysed and predicted");
    state.counters["report_kB"] = static_cast<double>(reportBytes) / 1e3;
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_EndOfShot)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
