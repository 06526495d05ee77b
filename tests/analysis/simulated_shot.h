#pragma once

// One shot of the simulated rig (config/sim.rig.json at pace "fast"), acquired the way a real
// shot is — negotiated scan, fire line, daq::Acquisition with the loop-back, fire scheduled at the
// end of the pre-trigger — and converted to analysis::ShotData in engineering units. The truth the
// simulator drew for the shot comes back through `truth`, so tests can compare what the analysis
// finds with what the shot really was.

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include "analysis/shot_analysis.h"
#include "daq/acquisition.h"
#include "daq/rig_file.h"
#include "daq/scaling.h"
#include "hw_sim/rig_simulator.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"
#include "tests/support/cases.h"

namespace ats::test {

/// What the simulated shot really was.
struct SimulatedShotTruth {
  hw_sim::ShotTruth truth;                   ///< the drawn deployment and plunger delay
  std::optional<std::uint64_t> fireScan;     ///< the scan the rig first saw the fire line active
  std::optional<std::uint64_t> ruptureScan;  ///< the scan from which the diaphragm is open
  model::Case nominal;                       ///< the case as set up (sim.case)
};

/// A simulated shot with `seed` and `spread` (0: the truth is the nominal case); `tweak` may
/// change the settings further (faults, noise, delays) before the backend is built. Throws
/// std::runtime_error if the acquisition does not end within a minute.
inline analysis::ShotData simulatedShot(std::uint64_t seed, double spread = 0.1,
                                        std::function<void(hw_sim::SimSettings&)> tweak = {},
                                        SimulatedShotTruth* truth = nullptr) {
  using namespace std::chrono_literals;
  daq::RigFile rig = daq::loadRigFile(configPath("sim.rig.json"));
  rig.sim["pace"] = "fast";
  hw_sim::SimSettings settings = hw_sim::parseSimSettings(rig);
  settings.rig.seed = seed;
  settings.rig.spread = spread;
  if (tweak)
    tweak(settings);
  const model::Case nominal = settings.rig.nominal;
  hw_sim::SimBackend backend(rig, settings);

  const daq::ScanSetup setup = daq::negotiateScan(backend, rig);
  backend.configureFireLine(rig.fire.line);
  const auto loopback = rig.loopbackIndex();
  const double threshold = loopback ? rig.channels[*loopback].loopbackThresholdV : 1.0;
  daq::Acquisition acquisition(backend, setup, daq::scalingOf(rig, setup), loopback, threshold);
  const double rate = setup.grantedRateHz();
  const std::uint64_t fireAt = daq::scansFor(rig.ai.pretriggerS, rate);
  const std::uint64_t pulse = daq::scansFor(rig.fire.pulseS, rate);
  if (!acquisition.scheduleFire(fireAt, pulse))
    throw std::runtime_error("simulatedShot: the fire could not be scheduled");
  acquisition.start();
  if (!acquisition.wait(60s))
    throw std::runtime_error("simulatedShot: the acquisition did not end");

  analysis::ShotData shot;
  shot.sampleRateHz = rate;
  shot.pretriggerScans = static_cast<std::size_t>(fireAt);
  if (const auto fire = acquisition.fire().fireScan())
    shot.fireScan = static_cast<std::size_t>(*fire);
  shot.targetMassKg = nominal.target.present ? nominal.target.massKg : 0.0;

  const auto& raw = acquisition.record();
  const auto& scaling = acquisition.scaling();
  const std::size_t channels = setup.channelCount();
  const std::size_t scans = channels ? raw.size() / channels : 0;
  for (std::size_t c = 0; c < channels; ++c) {
    std::vector<double>* target = nullptr;
    switch (scaling[c].role) {
      case daq::ChannelRole::ReservoirPressure:
        target = &shot.reservoirPressurePa;
        break;
      case daq::ChannelRole::BagPressure:
        target = &shot.bagPressurePa;
        break;
      case daq::ChannelRole::TargetAcceleration:
        target = &shot.accelerationMS2;
        break;
      default:
        break;
    }
    if (target == nullptr || !target->empty())
      continue;  // the first channel of each role, as the rig file's indexOf
    target->resize(scans);
    for (std::size_t s = 0; s < scans; ++s)
      (*target)[s] = scaling[c].engineering(raw[s * channels + c]);
  }

  if (truth != nullptr) {
    const hw_sim::RigSimulator* simulator = backend.currentShot();
    if (simulator == nullptr)
      throw std::runtime_error("simulatedShot: the backend ran no shot");
    truth->truth = simulator->truth();
    truth->fireScan = simulator->fireScan();
    truth->ruptureScan = simulator->ruptureScan();
    truth->nominal = nominal;
  }
  return shot;
}

}  // namespace ats::test
