#pragma once

#include <string>
#include <vector>

#include <comedilib.h>

#include "daq/backend.h"
#include "hw_sim/sim_settings.h"

/// The boards the stand-in emulates, as the Comedi kernel drivers describe them (COMEDI.md §3):
/// subdevices, channel counts, ranges, flags, and each driver's `*_cmdtest`.
namespace ats::hw_sim::standin {

/// Which driver's command test a subdevice runs.
enum class CommandKind {
  None,       ///< no command support: cmdtest/command fail with EIO (ECMDNOTSUPP)
  A2150,      ///< ni_at_a2150's a2150_ai_cmdtest
  NiMSeries,  ///< ni_mio_common's ni_ai_cmdtest (M series, 20 MHz timebase)
};

struct SubdeviceModel {
  int type = COMEDI_SUBD_UNUSED;
  unsigned flags = 0;  ///< static SDF_* flags (the dynamic BUSY/RUNNING/LOCK bits are added live)
  unsigned channels = 0;
  lsampl_t maxdata = 0;
  std::vector<comedi_range> ranges;
  unsigned maxChanlist = 0;  ///< the driver's len_chanlist
  CommandKind command = CommandKind::None;
  bool hasPoll = false;  ///< the driver implements COMEDI_POLL
  /// DIO only: lines configured together (8255: ports A, B, C low, C high); empty = per line.
  std::vector<unsigned> directionGroups;

  int sampleBytes() const { return (flags & SDF_LSAMPL) ? 4 : 2; }
};

struct DeviceModel {
  std::string driver;
  std::string board;
  std::vector<SubdeviceModel> subdevices;
  int readSubdevice = -1;
  int writeSubdevice = -1;
  /// A2150: the master clock periods of the board (ns); the scan period is one of them × 1, 2,
  /// 4, 8.
  std::vector<unsigned> clocksNs;
  unsigned aiSpeedNs = 0;  ///< fastest conversion (ns)
};

/// The analog input board of a board profile: "a2150c"/"a2150s" (ni_at_a2150) or "ni_m"
/// (ni_pcimio, PCI-6221: AI, AO, 32-line DIO).
DeviceModel analogBoard(BoardProfile profile);

/// A separate digital card carrying the fire line: 8255-like DIO subdevices for `Dio` lines,
/// pcl730-like DO subdevices for `Do` lines; `subdevices` of them, so the rig's subdevice exists.
DeviceModel digitalCard(daq::DigitalLineKind kind, int subdevices);

/// The driver's command test: returns the first failing stage 1–5 (0 = valid) and edits `cmd`
/// in place exactly as the driver does (sources masked, arguments clamped, timers rounded).
/// Stage 5 runs only when `cmd.chanlist` is not NULL.
int commandTest(const DeviceModel& device, const SubdeviceModel& subdevice, comedi_cmd& cmd);

/// a2150_get_timing: the master clock × {1,2,4,8} that realises `periodNs` under the
/// CMDF_ROUND_* rule in `flags`.
unsigned a2150Period(const std::vector<unsigned>& clocksNs, unsigned periodNs, unsigned flags);

/// ni_ns_to_timer/ni_timer_to_ns: `ns` rounded to a multiple of `clockNs` per CMDF_ROUND_*.
unsigned niRoundPeriod(unsigned ns, unsigned clockNs, unsigned flags);

}  // namespace ats::hw_sim::standin
