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
#include "tests/support/cases.h"

namespace ats::test {

/// The database's channel records (scaling, no samples) of a scan's channel list.
inline std::vector<db::ChannelRecord> channelRecordsOf(
    const daq::RigFile& rig, const std::vector<daq::ChannelScaling>& scaling) {
  std::vector<db::ChannelRecord> channels;
  for (std::size_t i = 0; i < scaling.size(); ++i) {
    const auto& s = scaling[i];
    db::ChannelRecord c;
    c.name = s.name;
    c.role = daq::toString(s.role);
    c.quantity = daq::toString(daq::quantityOf(s.role));
    c.unit = daq::siUnit(daq::quantityOf(s.role));
    c.sensorSerial = rig.channels[i].sensorSerial;
    c.scaling.maxdata = s.maxdata;
    c.scaling.rangeMinV = s.range.minV;
    c.scaling.rangeMaxV = s.range.maxV;
    for (std::size_t k = 0; k < 4; ++k)
      c.scaling.polynomial[k] = s.toVolts.coefficients[k];
    c.scaling.polynomialOrigin = s.toVolts.expansionOrigin;
    c.scaling.polynomialOrder = s.toVolts.order;
    c.scaling.softCalibrated = s.softCalibrated;
    c.scaling.sensitivityVPerSi = s.sensor.sensitivityVPerSi;
    c.scaling.offsetV = s.sensor.offsetV;
    c.scaling.invert = s.sensor.invert;
    channels.push_back(c);
  }
  return channels;
}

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
  run.channels = channelRecordsOf(rig, scaling);
  const auto& raw = acquisition.record();
  const std::size_t n = setup.channelCount();
  for (std::size_t c = 0; c < n; ++c) {
    for (std::size_t s = 0; s < raw.size() / n; ++s)
      run.channels[c].raw.push_back(raw[s * n + c]);
  }
  return run;
}

}  // namespace ats::test
