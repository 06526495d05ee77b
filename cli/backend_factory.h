#pragma once

#include <memory>

#include "daq/backend.h"
#include "daq/rig_file.h"
#include "rig/shot_controller.h"

namespace ats::cli {

/// The hardware of a rig file: the backend, and what "set the rig up for this shot" means for
/// it (nothing on a real rig, whose technician fills the reservoir; the nominal deployment of
/// the simulated one).
struct Hardware {
  std::unique_ptr<daq::Backend> backend;
  rig::RigPreparer prepareRig;
};

/// The composition root's one choice of hardware (ARCHITECTURE.md §3): the rig file's `backend`
/// selects the Comedi card or the simulated rig. Nothing else in the program knows which.
Hardware makeHardware(const daq::RigFile& rig);

}  // namespace ats::cli
