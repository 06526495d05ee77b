#include "cli/backend_factory.h"

#include "daq/comedi/comedi_backend.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"

namespace ats::cli {

Hardware makeHardware(const daq::RigFile& rig) {
  Hardware hardware;
  switch (rig.backend) {
    case daq::BackendKind::Comedi: {
      daq::ComediBackend::Options options;
      options.aiDevice = rig.ai.device;
      options.bufferBytes = rig.ai.bufferBytes;
      hardware.backend = std::make_unique<daq::ComediBackend>(options);
      break;
    }
    case daq::BackendKind::Sim: {
      auto sim = std::make_unique<hw_sim::SimBackend>(rig, hw_sim::parseSimSettings(rig));
      hw_sim::SimBackend* simulated = sim.get();
      hardware.prepareRig = [simulated](const rig::ShotSetup&, const model::Case& shot) {
        simulated->setNominalCase(shot);
      };
      hardware.backend = std::move(sim);
      break;
    }
  }
  return hardware;
}

}  // namespace ats::cli
