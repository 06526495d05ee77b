#pragma once

// Helpers for running the real ComediBackend against the comedilib stand-in
// (hw_sim/comedi_standin): a rig file written for the stand-in to read, and the read seam that
// turns the stand-in's end-of-stream after an overflow or a device loss into what a real card
// gives (-1 with EPIPE or ENODEV), which a socket cannot (COMEDI.md §6.1).

#include <dlfcn.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "daq/comedi/comedi_backend.h"
#include "daq/rig_file.h"
#include "tests/support/cases.h"

namespace ats::test {

/// A stand-in function looked up at run time (absent from the real libcomedi).
template <typename Function>
Function* standinSymbol(const char* name) {
  return reinterpret_cast<Function*>(dlsym(RTLD_DEFAULT, name));
}

inline bool standinLoaded() {
  return standinSymbol<int(int)>("ats_standin_overflowed") != nullptr;
}

/// ::read, except that the end of a stream the stand-in ended by an overflow or a device loss
/// reads as -1/EPIPE or -1/ENODEV, as it does on a card.
inline ssize_t standinRead(int fd, void* buffer, std::size_t bytes) {
  static auto* overflowed = standinSymbol<int(int)>("ats_standin_overflowed");
  static auto* lost = standinSymbol<int(int)>("ats_standin_device_lost");
  const ssize_t n = ::read(fd, buffer, bytes);
  if (n == 0 && overflowed != nullptr && overflowed(fd) != 0) {
    errno = EPIPE;
    return -1;
  }
  if (n == 0 && lost != nullptr && lost(fd) != 0) {
    errno = ENODEV;
    return -1;
  }
  return n;
}

/// The physical level of the fire line as the stand-in's rig sees it.
inline int standinFireLineLevel() {
  static auto* level = standinSymbol<int()>("ats_standin_fire_line_level");
  return level != nullptr ? level() : -1;
}

/// A shipped rig file, changed by `patch` (a JSON merge patch), with `sim.pace` fast and
/// `sim.case` made absolute, written to a temporary file that the stand-in is pointed at
/// (ATS_COMEDI_STANDIN_RIG), and a soft-calibration file for it (ATS_COMEDI_STANDIN_CALIBRATION).
/// Returns the parsed rig.
inline daq::RigFile standinRig(const std::string& shippedRig, const nlohmann::json& patch = {}) {
  std::ifstream in(configPath(shippedRig));
  nlohmann::json document = nlohmann::json::parse(in);
  document["sim"]["pace"] = "fast";
  document["sim"]["case"] = configPath("bag_a_ats.case.json");
  if (!patch.is_null())
    document.merge_patch(patch);
  static int counter = 0;
  const auto path =
      std::filesystem::temp_directory_path() /
      ("ats-standin-" + std::to_string(::getpid()) + "-" + std::to_string(++counter) + ".rig.json");
  std::ofstream(path) << document.dump(2);
  ::setenv("ATS_COMEDI_STANDIN_RIG", path.c_str(), 1);
  // A soft-calibrated card (the M series) has its calibration file, as after
  // comedi_soft_calibrate; tests of the missing file point this elsewhere.
  const auto calibration = std::filesystem::temp_directory_path() / "ats-standin.calibration";
  std::ofstream(calibration) << "stand-in calibration\n";
  ::setenv("ATS_COMEDI_STANDIN_CALIBRATION", calibration.c_str(), 1);
  return daq::loadRigFile(path.string());
}

inline std::unique_ptr<daq::ComediBackend> comediBackendFor(const daq::RigFile& rig) {
  daq::ComediBackend::Options options;
  options.aiDevice = rig.ai.device;
  options.bufferBytes = rig.ai.bufferBytes;
  options.read = standinRead;
  return std::make_unique<daq::ComediBackend>(options);
}

}  // namespace ats::test
