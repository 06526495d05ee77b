#pragma once

#include <memory>

#include "daq/backend.h"
#include "daq/rig_file.h"

namespace ats::cli {

/// The composition root's one choice of hardware (ARCHITECTURE.md §3): the rig file's `backend`
/// selects the Comedi card or the simulated rig. Nothing else in the program knows which.
std::unique_ptr<daq::Backend> makeBackend(const daq::RigFile& rig);

}  // namespace ats::cli
