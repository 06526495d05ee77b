#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <comedilib.h>

#include "board.h"
#include "daq/rig_file.h"
#include "hw_sim/sim_settings.h"
#include "stream.h"

/// The simulated lab bench behind the stand-in: the rig file in use, the boards it names (one
/// state per device path, shared by every comedi_open of that path, as a kernel device is), and
/// the fire line wired from a digital output into the simulated rig.
namespace ats::hw_sim::standin {

/// Environment variable naming the rig file (*.rig.json) that describes the simulated devices.
inline constexpr const char* kRigEnvironment = "ATS_COMEDI_STANDIN_RIG";
/// Environment variable overriding comedi_get_default_calibration_path.
inline constexpr const char* kCalibrationEnvironment = "ATS_COMEDI_STANDIN_CALIBRATION";

/// The rig file and its validated `sim` section, loaded at comedi_open.
struct RigContext {
  std::string path;
  daq::RigFile rig;
  SimSettings settings;
};

/// What the kernel keeps per subdevice.
struct SubdeviceState {
  std::uint32_t latch = 0;       ///< DO/DIO: the output register
  std::uint32_t outputMask = 0;  ///< DIO: lines configured as outputs; DO: every line
  std::vector<lsampl_t> analogOut;
  const comedi_t* busyOwner = nullptr;  ///< the open file that runs a command on it
  const comedi_t* lockOwner = nullptr;  ///< comedi_lock
  std::size_t bufferBytes = 0;          ///< streaming buffer (COMEDI_BUFCONFIG)
  std::size_t maxBufferBytes = 0;
};

/// One /dev/comediN as the kernel sees it.
struct PhysicalDevice {
  std::string path;
  DeviceModel model;
  bool analog = false;  ///< the rig's analog input board
  int minor = 0;        ///< N of /dev/comediN
  std::vector<SubdeviceState> subdevices;
  /// Set by the producer thread at sim.faults.device_loss_at_scan: every later call on the
  /// device fails with ENODEV and its outputs drop low, as an unpowered card's.
  std::atomic<bool> lost{false};
};

struct Bench {
  std::string rigPath;
  std::shared_ptr<const RigContext> rig;
  std::map<std::string, std::shared_ptr<PhysicalDevice>> devices;
  std::shared_ptr<SimHandle> activeSim;  ///< the simulator of the running command, if any
  int openHandles = 0;
  int pushedFireLevel = -1;  ///< the level the active simulator last heard of

  /// The physical level (0/1) of the rig's fire line: the output latch of a line configured as
  /// an output on a powered card; 0 otherwise (an undriven line is pulled low).
  int fireLevel() const;
  bool fireActive() const;
  /// Tells the active simulator when the fire line's level has changed.
  void fireLineChanged();
};

/// Serialises every comedilib call of the process (the kernel's dev->mutex, coarser).
std::mutex& globalMutex();
/// The bench of the most recent comedi_open; kept after the last close so the fire line can
/// still be inspected. Guarded by globalMutex().
std::shared_ptr<Bench>& currentBench();

/// The state a fresh device starts with: DIO lines inputs, DO lines low, the buffer sizes
/// from `sim.buffer_bytes`.
std::shared_ptr<PhysicalDevice> makeDevice(const std::string& path, DeviceModel model, bool analog,
                                           const SimSettings& settings);

/// Pin level of a digital line (0/1): output latch if it is an output, else 0.
int lineLevel(const PhysicalDevice& device, unsigned subdevice, unsigned channel);

}  // namespace ats::hw_sim::standin
