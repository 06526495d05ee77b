#pragma once

// A shot of the simulated rig through the real acquisition pipeline (SimBackend →
// daq::Acquisition), as the record the database keeps: raw counts with their scaling per
// channel, the setup the shot ran with, the fire scan. For tests of storage, the CLI and
// analysis that need a realistic run.

#include <chrono>
#include <cstdint>

#include "daq/acquisition.h"
#include "daq/rig_file.h"
#include "db/run_record.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"
#include "rig/run_channels.h"
#include "tests/support/cases.h"

namespace ats::test {

/// One complete simulated shot of config/sim.rig.json (fast pace), fired after the
/// pre-trigger, as a finished RunRecord (status complete, not stored).
inline db::RunRecord simulatedRun(std::uint64_t seed) {
  daq::RigFile rig = daq::loadRigFile(configPath("sim.rig.json"));
  rig.sim["pace"] = "fast";
  rig.sim["seed"] = seed;
  hw_sim::SimBackend backend(rig, hw_sim::parseSimSettings(rig));
  const daq::ScanSetup setup = daq::negotiateScan(backend, rig);
  backend.configureFireLine(rig.fire.line);
  const auto scaling = daq::scalingOf(rig, setup);
  daq::Acquisition acquisition(backend, setup, scaling, rig.loopbackIndex(), 1.0);
  const double rate = setup.grantedRateHz();
  acquisition.scheduleFire(daq::scansFor(rig.ai.pretriggerS, rate),
                           daq::scansFor(rig.fire.pulseS, rate));
  acquisition.start();
  acquisition.wait(std::chrono::seconds(60));

  const model::Case& nominal = backend.settings().rig.nominal;
  db::RunRecord run;
  run.header.startedUtc = db::utcNow();
  run.header.operatorName = "ci";
  run.header.sampleRateHz = rate;
  run.header.pretriggerScans = static_cast<std::int64_t>(daq::scansFor(rig.ai.pretriggerS, rate));
  run.header.setup = {{"bag", {{"id", "Bag A"}}},
                      {"target",
                       {{"name", "small"},
                        {"mass_kg", nominal.target.massKg},
                        {"standoff_m", nominal.target.standoffM}}},
                      {"reservoir",
                       {{"pressure_gauge_Pa", nominal.reservoir.pressureGaugePa},
                        {"orifice_diameter_m", nominal.reservoir.orificeDiameterM},
                        {"volume_m3", nominal.reservoir.volumeM3}}}};
  run.status = db::RunStatus::Complete;
  run.endedUtc = db::utcNow();
  const daq::FireRecord fire = acquisition.fire();
  if (fire.fireScan())
    run.fireScan = static_cast<std::int64_t>(*fire.fireScan());
  run.fireScanSource = daq::toString(fire.source());
  run.channels = rig::channelRecordsOf(rig, scaling);
  rig::fillRaw(run.channels, acquisition.record());
  return run;
}

}  // namespace ats::test
