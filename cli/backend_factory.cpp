#include "cli/backend_factory.h"

#include "daq/comedi/comedi_backend.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"

namespace ats::cli {

std::unique_ptr<daq::Backend> makeBackend(const daq::RigFile& rig) {
  switch (rig.backend) {
    case daq::BackendKind::Comedi: {
      daq::ComediBackend::Options options;
      options.aiDevice = rig.ai.device;
      options.bufferBytes = rig.ai.bufferBytes;
      return std::make_unique<daq::ComediBackend>(options);
    }
    case daq::BackendKind::Sim:
      return std::make_unique<hw_sim::SimBackend>(rig, hw_sim::parseSimSettings(rig));
  }
  return nullptr;
}

}  // namespace ats::cli
