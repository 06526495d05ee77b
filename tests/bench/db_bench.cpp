// Run storage (issue 4 targets on this machine): store a finished 0.5 s four-channel run ≤ 5 ms,
// open it ≤ 5 ms, list 10 000 runs with a filter ≤ 20 ms.
//   ./build/tests/bench/db_bench

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "db/run_store.h"
#include "model/log.h"

namespace ats {
namespace {

namespace fs = std::filesystem;

std::string freshDatabase(const char* name) {
  const fs::path path = fs::temp_directory_path() / (std::string("ats_db_bench_") + name +
                                                     std::to_string(::getpid()) + ".sqlite");
  for (const char* suffix : {"", "-wal", "-shm"})
    fs::remove(path.string() + suffix);
  return path.string();
}

/// A finished shot: 0.5 s at 5 kHz of four channels (P1, P2, ACC, FIRE) of raw counts.
db::RunRecord shot(int index) {
  db::RunRecord run;
  run.header.startedUtc = "2026-12-" + std::to_string(10 + index % 20) + "T10:00:00.000Z";
  run.header.operatorName = index % 3 == 0 ? "kim" : "lee";
  run.header.sampleRateHz = 5000;
  run.header.pretriggerScans = 500;
  run.header.setup = {
      {"bag", {{"id", "Bag A"}}},
      {"target",
       {{
            "name",
            "small",
        },
        {"standoff_m", 0.0254 * (index % 11)}}},
      {"reservoir", {{"pressure_gauge_Pa", 310264.0}, {"orifice_diameter_m", 0.0889}}}};
  run.status = db::RunStatus::Complete;
  for (const char* name : {"P1", "P2", "ACC", "FIRE"}) {
    db::ChannelRecord c;
    c.name = name;
    c.role = "spare";
    c.quantity = "voltage";
    c.unit = "V";
    c.scaling.polynomial = {-10, 20.0 / 65535, 0, 0};
    c.raw.resize(2500);
    for (std::size_t i = 0; i < c.raw.size(); ++i)
      c.raw[i] = static_cast<std::uint32_t>((i * 37 + index) % 65536);
    run.channels.push_back(std::move(c));
  }
  return run;
}

void BM_StoreFinishedRun(benchmark::State& state) {
  log::setLevel(spdlog::level::warn);
  db::Database database = db::Database::open(freshDatabase("store"));
  db::RunStore store(database);
  const db::RunRecord run = shot(1);
  for (auto _ : state)
    benchmark::DoNotOptimize(store.insertRun(run));
}
BENCHMARK(BM_StoreFinishedRun)->Unit(benchmark::kMillisecond);

void BM_OpenRun(benchmark::State& state) {
  log::setLevel(spdlog::level::warn);
  db::Database database = db::Database::open(freshDatabase("open"));
  db::RunStore store(database);
  const std::int64_t id = store.insertRun(shot(1));
  for (auto _ : state) {
    db::RunRecord run = store.load(id);
    benchmark::DoNotOptimize(run.channels.data());
  }
}
BENCHMARK(BM_OpenRun)->Unit(benchmark::kMillisecond);

void BM_ListTenThousandRunsFiltered(benchmark::State& state) {
  log::setLevel(spdlog::level::warn);
  db::Database database = db::Database::open(freshDatabase("list"));
  db::RunStore store(database);
  {  // 10 000 runs (small channels: the list reads no samples)
    db::RunRecord run = shot(0);
    for (auto& c : run.channels)
      c.raw.resize(8);
    database.connection().execute("PRAGMA synchronous = OFF");
    for (int i = 0; i < 10000; ++i) {
      run.header.uuid.clear();
      run.header.operatorName = i % 3 == 0 ? "kim" : "lee";
      run.header.setup["target"]["standoff_m"] = 0.0254 * (i % 11);
      store.insertRun(run);
    }
  }
  db::RunFilter filter;
  filter.operatorName = "kim";
  filter.standoffMinM = 0.05;
  filter.standoffMaxM = 0.2;
  filter.limit = 100;
  for (auto _ : state) {
    const auto page = store.list(filter);
    benchmark::DoNotOptimize(page.data());
    benchmark::DoNotOptimize(store.count(filter));
  }
}
BENCHMARK(BM_ListTenThousandRunsFiltered)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ats

BENCHMARK_MAIN();
