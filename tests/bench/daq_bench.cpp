// The acquisition pipeline: simulated backend → daq::Acquisition (reassembly, record, counters,
// ring) → a live-view consumer popping the ring.
//   ./build/tests/bench/daq_bench
// Targets (issue 3): unpaced ≥ 5 M samples/s; paced at the rig's real rate < 1 % of one core.

#include <benchmark/benchmark.h>

#include <ctime>
#include <stdexcept>

#include "daq/acquisition.h"
#include "daq/rig_file.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"
#include "model/log.h"

namespace ats {
namespace {

using namespace std::chrono_literals;

double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

daq::RigFile benchRig(const char* pace, double posttriggerS) {
  daq::RigFile rig = daq::loadRigFile(std::string(ATS_CONFIG_DIR) + "/sim.rig.json");
  rig.sim["pace"] = pace;
  rig.ai.posttriggerS = posttriggerS;
  return rig;
}

/// One shot with a fire after the pre-trigger; the caller's thread is the live view, popping
/// the ring every `viewInterval` as a GUI timer would. Returns the samples acquired.
std::uint64_t shoot(const daq::RigFile& rig, std::chrono::milliseconds viewInterval) {
  hw_sim::SimBackend backend(rig, hw_sim::parseSimSettings(rig));
  const daq::ScanSetup setup = daq::negotiateScan(backend, rig);
  backend.configureFireLine(rig.fire.line);
  daq::Acquisition acquisition(backend, setup, daq::scalingOf(rig, setup), rig.loopbackIndex(),
                               1.0);
  acquisition.scheduleFire(daq::scansFor(rig.ai.pretriggerS, setup.grantedRateHz()),
                           daq::scansFor(rig.fire.pulseS, setup.grantedRateHz()));
  std::vector<std::uint32_t> view(acquisition.liveView().capacityScans() * setup.channelCount());
  acquisition.start();
  auto& ring = acquisition.liveView();
  while (!acquisition.wait(viewInterval)) {
    benchmark::DoNotOptimize(ring.pop(view.data(), ring.capacityScans()));
  }
  ring.pop(view.data(), ring.capacityScans());
  if (acquisition.scansRead() != setup.scanCount) {
    throw std::runtime_error("the shot ended early: " + acquisition.outcome().message);
  }
  return acquisition.scansRead() * setup.channelCount();
}

void BM_PipelineUnpaced(benchmark::State& state) {
  log::setLevel(spdlog::level::warn);
  const daq::RigFile rig = benchRig("fast", 60.0);  // 0.1 + 60 s at 5 kHz × 4 channels
  std::uint64_t samples = 0;
  for (auto _ : state)
    samples += shoot(rig, 1ms);
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
BENCHMARK(BM_PipelineUnpaced)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PipelinePacedCpuShare(benchmark::State& state) {
  log::setLevel(spdlog::level::warn);
  const daq::RigFile rig = benchRig("realtime", 1.9);  // a 2 s shot in real time
  double cpu = 0;
  double wall = 0;
  for (auto _ : state) {
    const double cpu0 = processCpuSeconds();
    const auto wall0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(shoot(rig, 40ms));  // the live view at 25 Hz
    cpu += processCpuSeconds() - cpu0;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  }
  state.counters["core_percent"] = 100.0 * cpu / wall;
}
BENCHMARK(BM_PipelinePacedCpuShare)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace ats

BENCHMARK_MAIN();
