#include "backend.h"

#include <exception>

#include "model/log.h"

namespace ats::daq {

const char* toString(SubdeviceKind kind) {
  switch (kind) {
    case SubdeviceKind::AnalogInput:
      return "analog input";
    case SubdeviceKind::DigitalInputOutput:
      return "digital I/O";
    case SubdeviceKind::DigitalOutput:
      return "digital output";
    case SubdeviceKind::Other:
      return "other";
  }
  return "?";
}

const char* toString(Aref aref) {
  switch (aref) {
    case Aref::Ground:
      return "ground";
    case Aref::Common:
      return "common";
    case Aref::Differential:
      return "diff";
    case Aref::Other:
      return "other";
  }
  return "?";
}

bool forceFireLineSafe(Backend& backend) noexcept {
  try {
    backend.setFireLine(false);
    return true;
  } catch (const std::exception& e) {
    log::get("daq")->critical("could not drive the fire line to its safe level: {}", e.what());
  } catch (...) {
    log::get("daq")->critical("could not drive the fire line to its safe level");
  }
  return false;
}

}  // namespace ats::daq
